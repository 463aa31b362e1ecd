// Gmsh reader: MSH 2.x and 4.1, ASCII and binary.
//
// Labels: in 4.1 the label of an element is the (first) physical tag of its
// entity, or the entity tag when the entity has no physical group; in 2.x the
// first element tag (physical), or the second (elementary) when the physical
// tag is 0 or missing. A physical group named "material_<integer>" maps to
// that integer (see mesh_io.hpp). Node tags may be sparse and unordered:
// points come out in ascending tag order, and elements too (by element tag),
// which restores the original order of files written by hord.
#include <algorithm>
#include <map>
#include <numeric>
#include <tuple>
#include <unordered_map>

#include "io/mesh_io_impl.hpp"
#include "io/text_scan.hpp"

namespace hord::io {

namespace {

// Nodes per element type (gmsh.model.mesh.getElementProperties); 0 = unknown.
int nodes_per_element(std::int64_t type) {
  static constexpr int kNodes[] = {
      0,   2,   3,   4,   4,   8,   6,   5,   3,   6,   9,   10,  27,  18,  14,  1,   8,   20,  15,  13,
      9,   10,  12,  15,  15,  21,  4,   5,   6,   20,  35,  56,  22,  28,  0,   0,   16,  25,  36,  12,
      16,  20,  28,  36,  45,  55,  66,  49,  64,  81,  100, 121, 18,  21,  24,  27,  30,  24,  28,  32,
      36,  40,  7,   8,   9,   10,  11,  0,   0,   0,   0,   84,  120, 165, 220, 286, 0,   0,   0,   34,
      40,  46,  52,  58,  1,   1,   1,   1,   1,   1,   0,   0,   64,  125, 216, 343, 512, 729, 1000, 32,
      44,  56,  68,  80,  92,  104, 0,   0,   0,   0,   0,   0,   0,   0,   0,   0,   0,   0,   30,  55,
      91,  140, 204, 285, 385, 21,  29,  37,  45,  53,  61,  69,  1,   0,   0,   0,   0,   16};
  if (type < 0 || type >= static_cast<std::int64_t>(std::size(kNodes))) return 0;
  return kNodes[type];
}

constexpr std::int64_t kTet = 4, kTri = 2;

struct LabelStats {
  std::size_t physical = 0, entity = 0, none = 0;
  bool renamed = false;
};

template <class Cell>
struct Cells {
  std::vector<Cell> cells;
  std::vector<std::int32_t> labels;
  std::vector<std::uint64_t> tags;
  LabelStats stats;
};

// Reorders cells by element tag. When the tags are a permutation of a
// contiguous range (files written by hord or Gmsh) each cell is scattered to
// its place in O(n) with sequential reads; otherwise (sparse or duplicate
// tags) a stable sort.
template <class Cell>
void order_by_tag(Cells<Cell>& c) {
  const std::size_t n = c.tags.size();
  if (n < 2 || std::is_sorted(c.tags.begin(), c.tags.end())) return;
  const auto [lo_it, hi_it] = std::minmax_element(c.tags.begin(), c.tags.end());
  const std::uint64_t lo = *lo_it, hi = *hi_it;
  std::vector<Cell> cells;
  std::vector<std::int32_t> labels;
  bool done = false;
  if (hi - lo + 1 == n) {
    std::vector<std::uint64_t> seen((n + 63) / 64, 0);
    done = true;
    for (std::size_t i = 0; i < n && done; ++i) {
      const auto d = static_cast<std::size_t>(c.tags[i] - lo);
      done = !(seen[d / 64] >> (d % 64) & 1);  // a duplicate tag: not a permutation
      seen[d / 64] |= std::uint64_t(1) << (d % 64);
    }
    if (done) {
      cells.resize(n);
      labels.resize(n);
      for (std::size_t i = 0; i < n; ++i) {
        const auto d = static_cast<std::size_t>(c.tags[i] - lo);
        cells[d] = c.cells[i];
        labels[d] = c.labels[i];
      }
    }
  }
  if (!done) {
    std::vector<std::size_t> perm(n);  // perm[new] = old
    std::iota(perm.begin(), perm.end(), std::size_t{0});
    std::stable_sort(perm.begin(), perm.end(), [&](std::size_t a, std::size_t b) { return c.tags[a] < c.tags[b]; });
    cells.resize(n);
    labels.resize(n);
    for (std::size_t i = 0; i < n; ++i) cells[i] = c.cells[perm[i]], labels[i] = c.labels[perm[i]];
  }
  c.cells = std::move(cells);
  c.labels = std::move(labels);
  c.tags.clear();
  c.tags.shrink_to_fit();
}

// (dimension, tag) -> map key; unsigned arithmetic, so absurd values from a
// corrupt file cannot overflow (they merely never match).
std::int64_t key(std::int64_t dim, std::int64_t tag) {
  return static_cast<std::int64_t>((static_cast<std::uint64_t>(dim) << 40) ^ static_cast<std::uint64_t>(tag));
}

class MshParser {
 public:
  MshParser(std::string_view text, const MeshReadOptions& options)
      : text_(text), cur_(text), bc_(text), geometrical_(options.label_array == "gmsh:geometrical") {
    if (!options.label_array.empty() && options.label_array != "gmsh:physical" &&
        options.label_array != "gmsh:geometrical")
      throw Failure(fmt::format("label array \"{}\" does not exist in .msh files (use gmsh:physical or "
                                "gmsh:geometrical)",
                                excerpt(options.label_array, 60)));
  }

  RawMesh run() {
    if (cur_.peek() != "$MeshFormat") throw Failure("not a Gmsh file (no $MeshFormat at the start)");
    bool seen_elements = false;
    while (!cur_.at_end()) {
      const std::string_view tok = cur_.token();
      if (tok.size() < 2 || tok[0] != '$') cur_.fail(fmt::format("expected a $Section, got \"{}\"", excerpt(tok)));
      const std::string name(tok.substr(1));
      try {
        if (name == "MeshFormat") mesh_format();
        else if (name == "PhysicalNames") physical_names();
        else if (name == "Entities" && v41_) entities();
        else if (name == "Nodes") nodes();
        else if (name == "Elements") {
          if (!seen_nodes_) cur_.fail("$Elements before $Nodes");
          elements();
          seen_elements = true;
        } else {
          skip_section(name);
          continue;
        }
        cur_.expect("$End" + name);
      } catch (const Failure& e) {
        throw Failure(fmt::format("${}: {}", name, e.what()));
      }
    }
    if (!seen_nodes_) throw Failure("no $Nodes section");
    if (!seen_elements) throw Failure("no $Elements section");
    order_by_tag(tets_);
    order_by_tag(tris_);
    RawMesh raw;
    raw.points = std::move(points_);
    raw.label_source = label_source(tets_.cells.empty() ? tris_.stats : tets_.stats);
    raw.tets = std::move(tets_.cells);
    raw.tet_labels = std::move(tets_.labels);
    raw.tris = std::move(tris_.cells);
    raw.tri_labels = std::move(tris_.labels);
    raw.ignored = ignored_;
    raw.format = fmt::format("msh {} {}", v41_ ? "4.1" : version_, binary_ ? "binary" : "ascii");
    return raw;
  }

 private:
  // ---- low-level reads ----
  void begin_binary() { bc_.seek(cur_.pos()); }
  void end_binary() { cur_.seek(bc_.pos()); }
  std::uint64_t bin_size(const char* what) {
    return dsize_ == 8 ? bc_.get<std::uint64_t>(what) : bc_.get<std::uint32_t>(what);
  }
  std::int32_t bin_int(const char* what) { return bc_.get<std::int32_t>(what); }
  std::uint64_t count(const char* what) {
    if (binary_ && v41_) return bin_size(what);
    const auto v = cur_.integer<std::int64_t>(what);
    if (v < 0) cur_.fail(fmt::format("negative {} {}", what, v));
    return static_cast<std::uint64_t>(v);
  }
  std::int64_t ascii_int(const char* what) { return cur_.integer<std::int64_t>(what); }
  // Binary data starts right after the line of the section header.
  void binary_start() {
    if (binary_) {
      cur_.skip_line();
      begin_binary();
    }
  }

  void skip_section(const std::string& name) {
    const std::string end = "$End" + name;
    std::size_t p = cur_.pos();
    for (;;) {
      p = text_.find(end, p);
      if (p == std::string_view::npos) throw Failure(fmt::format("${}: no {} (truncated file?)", name, end));
      const bool line_start = p > 0 && (text_[p - 1] == '\n' || text_[p - 1] == '\r');
      if (line_start) break;
      p += end.size();
    }
    cur_.seek(p + end.size());
  }

  // ---- sections ----
  void mesh_format() {
    const std::string_view v = cur_.token();
    version_ = std::string(v);
    if (v == "4.1") v41_ = true;
    else if (v == "2.2" || v == "2.1" || v == "2.0" || v == "2") v41_ = false;
    else if (v.substr(0, 1) == "4" || v.substr(0, 1) == "3")
      cur_.fail(fmt::format("MSH version {} is not supported (only 2.x and 4.1)", excerpt(v)));
    else cur_.fail(fmt::format("unknown MSH version \"{}\"", excerpt(v)));
    const auto ft = ascii_int("the file type");
    if (ft != 0 && ft != 1) cur_.fail(fmt::format("file type {} (expected 0 ascii or 1 binary)", ft));
    binary_ = ft == 1;
    const auto ds = ascii_int("the data size");
    if (ds != 8 && !(v41_ && ds == 4)) cur_.fail(fmt::format("data size {} is not supported", ds));
    dsize_ = static_cast<int>(ds);
    if (binary_) {
      cur_.skip_line();
      begin_binary();
      const std::int32_t one = bin_int("the byte order mark");
      if (one != 1) {
        if (one == 0x01000000) throw Failure("big-endian binary files are not supported");
        throw Failure(fmt::format("bad byte order mark {} (corrupt binary header)", one));
      }
      end_binary();
    }
  }

  void physical_names() {
    const auto count_names = ascii_int("the number of physical names");
    if (count_names < 0) cur_.fail(fmt::format("negative number of physical names {}", count_names));
    const auto n = static_cast<std::uint64_t>(count_names);
    check_count(n, 6, cur_.remaining(), "physical names");
    for (std::uint64_t i = 0; i < n; ++i) {
      const auto dim = ascii_int("a dimension");
      const auto tag = ascii_int("a physical tag");
      cur_.skip_space();
      // The name is quoted and may contain spaces.
      std::size_t p = cur_.pos();
      const std::string_view t = text_;
      if (p >= t.size() || t[p] != '"') cur_.fail("expected a quoted physical name");
      const std::size_t e = t.find('"', p + 1);
      const std::size_t nl = t.find('\n', p + 1);
      if (e == std::string_view::npos || (nl != std::string_view::npos && nl < e)) cur_.fail("unterminated physical name");
      const std::string_view name = t.substr(p + 1, e - p - 1);
      cur_.seek(e + 1);
      // "material_<integer>" names the label of the group.
      constexpr std::string_view prefix = "material_";
      if (name.substr(0, prefix.size()) == prefix) {
        std::int32_t label = 0;
        const char* b = name.data() + prefix.size();
        const char* en = name.data() + name.size();
        const auto r = std::from_chars(b, en, label);
        if (r.ec == std::errc() && r.ptr == en && b != en) name_label_[key(dim, tag)] = label;
      }
    }
  }

  void entities() {
    binary_start();
    std::uint64_t n[4];
    for (auto& x : n) x = count("an entity count");
    const std::size_t avail = binary_ ? bc_.remaining() : cur_.remaining();
    for (int dim = 0; dim < 4; ++dim) {
      // Points take at least 4 numbers, other entities 9.
      check_count(n[dim], binary_ ? (dim == 0 ? 36 : 68) : (dim == 0 ? 10 : 20), avail, "entity");
      for (std::uint64_t i = 0; i < n[dim]; ++i) {
        std::int64_t tag;
        if (binary_) {
          tag = bin_int("an entity tag");
          bc_.skip(dim == 0 ? 24 : 48, "entity coordinates");
        } else {
          tag = ascii_int("an entity tag");
          for (int k = 0; k < (dim == 0 ? 3 : 6); ++k) (void)cur_.real("an entity coordinate");
        }
        const std::uint64_t nphys = count("the number of physical tags");
        std::int64_t first = 0;
        check_count(nphys, binary_ ? 4 : 2, binary_ ? bc_.remaining() : cur_.remaining(), "physical tags");
        for (std::uint64_t k = 0; k < nphys; ++k) {
          const std::int64_t p = binary_ ? bin_int("a physical tag") : ascii_int("a physical tag");
          if (k == 0) first = p;
        }
        entity_physical_[key(dim, tag)] = first;
        if (dim > 0) {
          const std::uint64_t nb = count("the number of bounding entities");
          if (binary_) {
            check_count(nb, 4, bc_.remaining(), "bounding entities");
            bc_.skip(nb * 4, "bounding entities");
          } else {
            check_count(nb, 2, cur_.remaining(), "bounding entities");
            for (std::uint64_t k = 0; k < nb; ++k) (void)ascii_int("a bounding entity");
          }
        }
      }
    }
    if (binary_) end_binary();
  }

  void nodes() {
    if (seen_nodes_) cur_.fail("second $Nodes section");
    seen_nodes_ = true;
    if (v41_) nodes41();
    else nodes22();
    index_nodes();
  }

  void nodes41() {
    binary_start();
    const std::uint64_t nblocks = count("the number of node blocks");
    const std::uint64_t total = count("the number of nodes");
    (void)count("the minimum node tag");
    (void)count("the maximum node tag");
    const std::size_t avail = binary_ ? bc_.remaining() : cur_.remaining();
    check_count(total, binary_ ? std::uint64_t(dsize_) + 24 : 8, avail, "node");
    check_count(nblocks, binary_ ? 12 + std::uint64_t(dsize_) : 8, avail, "node block");
    tags_.reserve(static_cast<std::size_t>(total));
    points_.reserve(static_cast<std::size_t>(total));
    for (std::uint64_t b = 0; b < nblocks; ++b) {
      std::int64_t dim, parametric;
      std::uint64_t n;
      if (binary_) {
        dim = bin_int("an entity dimension");
        (void)bin_int("an entity tag");
        parametric = bin_int("the parametric flag");
        n = bin_size("the number of nodes in a block");
      } else {
        dim = ascii_int("an entity dimension");
        (void)ascii_int("an entity tag");
        parametric = ascii_int("the parametric flag");
        n = count("the number of nodes in a block");
      }
      if (dim < 0 || dim > 3) throw Failure(fmt::format("node block {}: entity dimension {}", b + 1, dim));
      if (parametric != 0 && parametric != 1) throw Failure(fmt::format("node block {}: parametric flag {}", b + 1, parametric));
      if (n > total - tags_.size())
        throw Failure(fmt::format("node blocks hold more nodes than the {} in the header", total));
      const std::size_t extra = parametric ? static_cast<std::size_t>(dim) : 0;
      const std::size_t base = tags_.size();
      tags_.resize(base + n);
      points_.resize(base + n);
      if (binary_) {
        bc_.need(n * (std::uint64_t(dsize_) + 8 * (3 + extra)), "node block");
        for (std::size_t i = 0; i < n; ++i) tags_[base + i] = bin_size("a node tag");
        if (extra == 0) {
          // (memcpy from/to a null pointer is undefined even for 0 bytes: an empty block, found by fuzz_msh)
          if (n > 0) std::memcpy(points_.data() + base, bc_.ptr(), n * 24);
          bc_.skip(n * 24, "coordinates");
        } else {
          for (std::size_t i = 0; i < n; ++i) {
            for (auto& x : points_[base + i]) x = bc_.get<double>("a coordinate");
            bc_.skip(8 * extra, "parametric coordinates");
          }
        }
        for (std::size_t i = 0; i < n; ++i)
          for (const double x : points_[base + i])
            if (!std::isfinite(x)) throw Failure(fmt::format("node block {}: non-finite coordinate", b + 1));
      } else {
        for (std::size_t i = 0; i < n; ++i) tags_[base + i] = node_tag();
        for (std::size_t i = 0; i < n; ++i) {
          for (auto& x : points_[base + i]) x = cur_.real("a coordinate");
          for (std::size_t k = 0; k < extra; ++k) (void)cur_.real("a parametric coordinate");
        }
      }
    }
    if (tags_.size() != total)
      throw Failure(fmt::format("node blocks hold {} nodes, the header says {}", tags_.size(), total));
    if (binary_) {
      end_binary();
    }
  }

  std::uint64_t node_tag() {
    const auto t = ascii_int("a node tag");
    if (t < 1) cur_.fail(fmt::format("node tag {} (must be positive)", t));
    return static_cast<std::uint64_t>(t);
  }

  void nodes22() {
    const std::uint64_t n = count("the number of nodes");
    check_count(n, binary_ ? 28 : 8, cur_.remaining(), "node");
    tags_.resize(static_cast<std::size_t>(n));
    points_.resize(static_cast<std::size_t>(n));
    if (binary_) {
      cur_.skip_line();
      begin_binary();
      bc_.need(n * 28, "nodes");
      for (std::size_t i = 0; i < n; ++i) {
        const std::int32_t t = bin_int("a node tag");
        if (t < 1) throw Failure(fmt::format("node {}: tag {} (must be positive)", i + 1, t));
        tags_[i] = static_cast<std::uint64_t>(t);
        for (auto& x : points_[i]) {
          x = bc_.get<double>("a coordinate");
          if (!std::isfinite(x)) throw Failure(fmt::format("node {}: non-finite coordinate", t));
        }
      }
      end_binary();
    } else {
      for (std::size_t i = 0; i < n; ++i) {
        tags_[i] = node_tag();
        for (auto& x : points_[i]) x = cur_.real("a coordinate");
      }
    }
  }

  // Points in ascending tag order; tag -> index through a table (dense tags)
  // or a sorted list (sparse tags).
  void index_nodes() {
    const std::size_t n = tags_.size();
    if (n == 0) return;
    const auto [lo, hi] = std::minmax_element(tags_.begin(), tags_.end());
    min_tag_ = *lo;
    std::vector<std::size_t> perm;  // perm[new] = old
    if (*hi - *lo < 4 * std::uint64_t(n) + 1024) {
      dense_.assign(static_cast<std::size_t>(*hi - *lo + 1), -1);
      for (std::size_t i = 0; i < n; ++i) {
        auto& slot = dense_[static_cast<std::size_t>(tags_[i] - min_tag_)];
        if (slot >= 0) throw Failure(fmt::format("duplicate node tag {}", tags_[i]));
        slot = static_cast<std::int32_t>(i);
      }
      bool identity = true;
      std::int32_t k = 0;
      perm.reserve(n);
      for (auto& slot : dense_)
        if (slot >= 0) {
          identity = identity && slot == k;
          perm.push_back(static_cast<std::size_t>(slot));
          slot = k++;
        }
      if (identity) perm.clear();
    } else {
      perm.resize(n);
      std::iota(perm.begin(), perm.end(), std::size_t{0});
      std::sort(perm.begin(), perm.end(), [&](std::size_t a, std::size_t b) { return tags_[a] < tags_[b]; });
      sorted_.resize(n);
      for (std::size_t i = 0; i < n; ++i) sorted_[i] = tags_[perm[i]];
      for (std::size_t i = 1; i < n; ++i)
        if (sorted_[i] == sorted_[i - 1]) throw Failure(fmt::format("duplicate node tag {}", sorted_[i]));
    }
    if (!perm.empty()) {
      std::vector<Vec<3>> p(n);
      for (std::size_t i = 0; i < n; ++i) p[i] = points_[perm[i]];
      points_ = std::move(p);
    }
    tags_.clear();
    tags_.shrink_to_fit();
  }

  std::int32_t node_index(std::uint64_t tag) const {
    if (!dense_.empty()) {
      if (tag < min_tag_ || tag - min_tag_ >= dense_.size()) return -1;
      return dense_[static_cast<std::size_t>(tag - min_tag_)];
    }
    const auto it = std::lower_bound(sorted_.begin(), sorted_.end(), tag);
    if (it == sorted_.end() || *it != tag) return -1;
    return static_cast<std::int32_t>(it - sorted_.begin());
  }

  std::int32_t node_ref(std::uint64_t tag, std::uint64_t element) const {
    std::int32_t i = -1;
    if (!dense_.empty()) {  // the common case, inline
      if (tag - min_tag_ < dense_.size()) i = dense_[static_cast<std::size_t>(tag - min_tag_)];
    } else {
      i = node_index(tag);
    }
    if (i < 0) throw Failure(fmt::format("element {} refers to node {}, which is not in $Nodes", element, tag));
    return i;
  }

  // Physical tag -> label (through "material_<label>" names).
  std::int32_t physical_label(std::int64_t dim, std::int64_t phys, LabelStats& st) const {
    const auto it = name_label_.find(key(dim, phys));
    if (it != name_label_.end()) {
      st.renamed = st.renamed || it->second != phys;
      return it->second;
    }
    return to_label(phys);
  }
  static std::int32_t to_label(std::int64_t v) {
    if (v < INT32_MIN || v > INT32_MAX) throw Failure(fmt::format("tag {} does not fit a label", v));
    return static_cast<std::int32_t>(v);
  }

  // Label of the elements of entity (dim, tag) in 4.1.
  std::int32_t entity_label(std::int64_t dim, std::int64_t tag, std::uint64_t n, LabelStats& st) const {
    if (!geometrical_) {
      const auto it = entity_physical_.find(key(dim, tag));
      if (it != entity_physical_.end() && it->second != 0) {
        st.physical += n;
        return physical_label(dim, it->second, st);
      }
    }
    st.entity += n;
    return to_label(tag);
  }

  void elements() {
    if (v41_) elements41();
    else elements22();
  }

  // Room for `n` more cells, where `left` (>= n) is what the header says may
  // still come: reserving for all of it avoids regrowing per block, and costs
  // only address space for what is never used.
  template <class Cell>
  void reserve_cells(Cells<Cell>& c, std::uint64_t n, std::uint64_t left) {
    const std::size_t need = c.cells.size() + static_cast<std::size_t>(n);
    if (need <= c.cells.capacity()) return;
    const std::size_t want = c.cells.size() + static_cast<std::size_t>(left);
    c.cells.reserve(want);
    c.labels.reserve(want);
    c.tags.reserve(want);
  }

  void elements41() {
    binary_start();
    const std::uint64_t nblocks = count("the number of element blocks");
    const std::uint64_t total = count("the number of elements");
    (void)count("the minimum element tag");
    (void)count("the maximum element tag");
    const std::size_t avail = binary_ ? bc_.remaining() : cur_.remaining();
    check_count(total, binary_ ? 2 * std::uint64_t(dsize_) : 4, avail, "element");
    check_count(nblocks, binary_ ? 12 + std::uint64_t(dsize_) : 8, avail, "element block");
    std::uint64_t seen = 0;
    for (std::uint64_t b = 0; b < nblocks; ++b) {
      std::int64_t dim, etag, type;
      std::uint64_t n;
      if (binary_) {
        dim = bin_int("an entity dimension");
        etag = bin_int("an entity tag");
        type = bin_int("an element type");
        n = bin_size("the number of elements in a block");
      } else {
        dim = ascii_int("an entity dimension");
        etag = ascii_int("an entity tag");
        type = ascii_int("an element type");
        n = count("the number of elements in a block");
      }
      const int nn = nodes_per_element(type);
      if (nn == 0) throw Failure(fmt::format("element block {}: unsupported element type {}", b + 1, type));
      if (n > total - seen)
        throw Failure(fmt::format("element blocks hold more elements than the {} in the header", total));
      const std::uint64_t left = total - seen;
      seen += n;
      const auto per = static_cast<std::uint64_t>(nn + 1);
      if (binary_) bc_.need(n * per * std::uint64_t(dsize_), "element block");
      if (type == kTet) block41(tets_, dim, etag, n, left);
      else if (type == kTri) block41(tris_, dim, etag, n, left);
      else {
        ignored_ += n;
        if (binary_) bc_.skip(n * per * std::uint64_t(dsize_), "elements");
        else
          for (std::uint64_t i = 0; i < n * per; ++i) (void)ascii_int("a node tag");
      }
    }
    if (seen != total) throw Failure(fmt::format("element blocks hold {} elements, the header says {}", seen, total));
    if (binary_) end_binary();
  }

  template <class Cell>
  void block41(Cells<Cell>& c, std::int64_t dim, std::int64_t etag, std::uint64_t n, std::uint64_t left) {
    const std::int32_t label = entity_label(dim, etag, n, c.stats);
    reserve_cells(c, n, left);
    if (binary_ && dsize_ == 8) {
      // The caller checked the whole block is in the file: decode it directly.
      const char* p = bc_.ptr();
      for (std::uint64_t i = 0; i < n; ++i) {
        std::uint64_t rec[std::tuple_size_v<Cell> + 1];
        std::memcpy(rec, p, sizeof rec);
        p += sizeof rec;
        Cell cell;
        for (std::size_t k = 0; k < cell.size(); ++k) cell[k] = node_ref(rec[k + 1], rec[0]);
        c.cells.push_back(cell);
        c.labels.push_back(label);
        c.tags.push_back(rec[0]);
      }
      bc_.skip(static_cast<std::size_t>(p - bc_.ptr()), "elements");
      return;
    }
    for (std::uint64_t i = 0; i < n; ++i) {
      Cell cell{};
      const std::uint64_t tag = binary_ ? bin_size("an element tag") : static_cast<std::uint64_t>(ascii_int("an element tag"));
      for (auto& v : cell) v = node_ref(binary_ ? bin_size("a node tag") : static_cast<std::uint64_t>(ascii_int("a node tag")), tag);
      c.cells.push_back(cell);
      c.labels.push_back(label);
      c.tags.push_back(tag);
    }
  }

  // 2.x label from the element tags.
  std::int32_t label22(std::int64_t dim, const std::int64_t* t, std::int64_t ntags, LabelStats& st) const {
    if (!geometrical_ && ntags >= 1 && t[0] != 0) {
      ++st.physical;
      return physical_label(dim, t[0], st);
    }
    if (ntags >= 2) {
      ++st.entity;
      return to_label(t[1]);
    }
    ++st.none;
    return 1;
  }

  void elements22() {
    const std::uint64_t total = count("the number of elements");
    check_count(total, binary_ ? 16 : 8, cur_.remaining(), "element");
    std::int64_t t[64];
    if (binary_) {
      cur_.skip_line();
      begin_binary();
      std::uint64_t seen = 0;
      while (seen < total) {
        const std::int64_t type = bin_int("an element type");
        const std::int64_t nfollow = bin_int("an element count");
        const std::int64_t ntags = bin_int("a tag count");
        const int nn = nodes_per_element(type);
        if (nn == 0) throw Failure(fmt::format("unsupported element type {}", type));
        if (nfollow < 0 || static_cast<std::uint64_t>(nfollow) > total - seen)
          throw Failure(fmt::format("element header claims {} elements, more than the {} left", nfollow, total - seen));
        if (ntags < 0 || ntags > 64) throw Failure(fmt::format("{} tags per element", ntags));
        const auto per = static_cast<std::uint64_t>(1 + ntags + nn);
        bc_.need(static_cast<std::uint64_t>(nfollow) * per * 4, "elements");
        if (type != kTet && type != kTri) {
          ignored_ += static_cast<std::uint64_t>(nfollow);
          bc_.skip(static_cast<std::uint64_t>(nfollow) * per * 4, "elements");
        } else {
          const std::int64_t dim = type == kTet ? 3 : 2;
          if (type == kTet) reserve_cells(tets_, static_cast<std::uint64_t>(nfollow), total - seen);
          else reserve_cells(tris_, static_cast<std::uint64_t>(nfollow), total - seen);
          // The whole run was checked to be in the file: decode it directly.
          const char* p = bc_.ptr();
          auto next = [&] {
            std::int32_t v;
            std::memcpy(&v, p, 4);
            p += 4;
            return v;
          };
          for (std::int64_t e = 0; e < nfollow; ++e) {
            const std::int64_t id = next();
            for (std::int64_t k = 0; k < ntags; ++k) t[k] = next();
            auto node = [&] { return static_cast<std::uint64_t>(static_cast<std::uint32_t>(next())); };
            if (type == kTet) add22(tets_, dim, id, t, ntags, node);
            else add22(tris_, dim, id, t, ntags, node);
          }
          bc_.skip(static_cast<std::size_t>(p - bc_.ptr()), "elements");
        }
        seen += static_cast<std::uint64_t>(nfollow);
      }
      end_binary();
      return;
    }
    for (std::uint64_t e = 0; e < total; ++e) {
      const std::int64_t id = ascii_int("an element tag");
      const std::int64_t type = ascii_int("an element type");
      const std::int64_t ntags = ascii_int("a tag count");
      const int nn = nodes_per_element(type);
      if (nn == 0) cur_.fail(fmt::format("unsupported element type {}", type));
      if (ntags < 0 || ntags > 64) cur_.fail(fmt::format("{} tags per element", ntags));
      for (std::int64_t k = 0; k < ntags; ++k) t[k] = ascii_int("an element tag");
      auto next_node = [&] {
        const auto v = ascii_int("a node tag");
        return v < 0 ? std::uint64_t(0) : static_cast<std::uint64_t>(v);
      };
      if (type == kTet) {
        reserve_cells(tets_, 1, total - e);
        add22(tets_, 3, id, t, ntags, next_node);
      } else if (type == kTri) {
        reserve_cells(tris_, 1, total - e);
        add22(tris_, 2, id, t, ntags, next_node);
      }
      else {
        ++ignored_;
        for (int k = 0; k < nn; ++k) (void)ascii_int("a node tag");
      }
    }
  }

  template <class Cell, class Next>
  void add22(Cells<Cell>& c, std::int64_t dim, std::int64_t id, const std::int64_t* t, std::int64_t ntags, Next&& next) {
    Cell cell{};
    const auto tag = static_cast<std::uint64_t>(id < 0 ? 0 : id);
    for (auto& v : cell) v = node_ref(next(), tag);
    c.cells.push_back(cell);
    c.labels.push_back(label22(dim, t, ntags, c.stats));
    c.tags.push_back(tag);
  }

  std::string label_source(const LabelStats& st) const {
    if (geometrical_) return "gmsh:geometrical";
    const std::size_t any = st.physical + st.entity + st.none;
    if (any == 0) return "gmsh:physical";
    std::string s;
    if (st.physical == any) s = "gmsh:physical";
    else if (st.entity == any) s = "gmsh:geometrical (no physical groups)";
    else if (st.none == any) return "none (all cells label 1)";
    else s = fmt::format("gmsh:physical ({} cells without a physical group use their entity tag, {} without tags are 1)",
                         st.entity, st.none);
    if (st.renamed) s += " (material_<label> names)";
    return s;
  }

  std::string_view text_;
  TextCursor cur_;
  ByteCursor bc_;
  bool geometrical_ = false;
  bool seen_nodes_ = false;
  bool v41_ = false, binary_ = false;
  int dsize_ = 8;
  std::string version_;
  std::unordered_map<std::int64_t, std::int32_t> name_label_;
  std::unordered_map<std::int64_t, std::int64_t> entity_physical_;
  std::vector<std::uint64_t> tags_;
  std::vector<Vec<3>> points_;
  std::uint64_t min_tag_ = 0;
  std::vector<std::int32_t> dense_;
  std::vector<std::uint64_t> sorted_;
  Cells<std::array<std::int32_t, 4>> tets_;
  Cells<std::array<std::int32_t, 3>> tris_;
  std::size_t ignored_ = 0;
};

}  // namespace

RawMesh read_msh(std::string_view text, const MeshReadOptions& options) { return MshParser(text, options).run(); }

}  // namespace hord::io
