#include "hord/select_labels.hpp"

#include <fmt/format.h>

#include <array>
#include <cctype>
#include <cstdint>
#include <vector>

namespace hord {

namespace {

std::string strip(const std::string& s) {
  std::size_t b = 0, e = s.size();
  while (b < e && std::isspace(static_cast<unsigned char>(s[b]))) ++b;
  while (e > b && std::isspace(static_cast<unsigned char>(s[e - 1]))) --e;
  return s.substr(b, e - b);
}

// A label: decimal digits only, value 0..kMaxLabel.
bool parse_label(const std::string& s, Label& out) {
  if (s.empty() || s.size() > 6) return false;
  long v = 0;
  for (char c : s) {
    if (c < '0' || c > '9') return false;
    v = v * 10 + (c - '0');
  }
  if (v > kMaxLabel) return false;
  out = static_cast<Label>(v);
  return true;
}

}  // namespace

Result<std::vector<LabelSpan>> parse_label_list(const std::string& spec) {
  std::vector<LabelSpan> out;
  if (strip(spec).empty()) return Error{"--labels: empty list (expected e.g. 3,7,12 or 1-40)"};
  std::size_t pos = 0;
  while (pos <= spec.size()) {
    const auto comma = spec.find(',', pos);
    const std::string item = strip(spec.substr(pos, comma == std::string::npos ? std::string::npos : comma - pos));
    pos = comma == std::string::npos ? spec.size() + 1 : comma + 1;
    if (item.empty()) return Error{fmt::format("--labels {}: empty item in the list", spec)};
    LabelSpan s;
    // A dash after the first character separates a range (labels are never negative).
    const auto dash = item.find('-', 1);
    bool ok = false;
    if (dash == std::string::npos) {
      ok = parse_label(item, s.first);
      s.last = s.first;
    } else {
      s.range = true;
      ok = parse_label(strip(item.substr(0, dash)), s.first) && parse_label(strip(item.substr(dash + 1)), s.last);
    }
    if (!ok)
      return Error{fmt::format("--labels {}: '{}' is not a label (0..{}) or a range A-B", spec, item, kMaxLabel)};
    if (s.first > s.last)
      return Error{fmt::format("--labels {}: range '{}' is empty (its first label is larger than its last)", spec, item)};
    out.push_back(s);
  }
  return out;
}

bool label_selected(const std::vector<LabelSpan>& keep, Label label) {
  for (const auto& s : keep)
    if (label >= s.first && label <= s.last) return true;
  return false;
}

template <int D>
Result<LabelImage<D>> select_labels(const LabelImage<D>& image, const std::vector<LabelSpan>& keep, Label background) {
  if (keep.empty()) return Error{"--labels: no label selected"};
  std::vector<char> present(kMaxLabel + 1, 0);
  for (Label l : image.labels) present[l] = 1;
  for (const auto& s : keep) {
    if (!s.range) {
      if (s.first == background)
        return Error{fmt::format("--labels: {} is the background label, which is never meshed (choose another "
                                 "background with --background)", s.first)};
      if (!present[s.first]) return Error{fmt::format("--labels: label {} is not in the image", s.first)};
      continue;
    }
    bool any = false;
    for (int l = s.first; l <= s.last && !any; ++l) any = present[static_cast<std::size_t>(l)] && l != background;
    if (!any) return Error{fmt::format("--labels: no label of the range {}-{} is in the image", s.first, s.last)};
  }
  // One table lookup per voxel.
  std::vector<Label> map(kMaxLabel + 1);
  for (int l = 0; l <= kMaxLabel; ++l)
    map[static_cast<std::size_t>(l)] = label_selected(keep, static_cast<Label>(l)) ? static_cast<Label>(l) : background;
  LabelImage<D> out;
  out.dims = image.dims;
  out.frame = image.frame;
  out.labels.resize(image.labels.size());
  for (std::size_t i = 0; i < image.labels.size(); ++i) out.labels[i] = map[image.labels[i]];
  return out;
}

template <int D>
Mesh<D> select_cells(const Mesh<D>& mesh, const std::vector<LabelSpan>& keep) {
  Mesh<D> out;
  out.points = mesh.points;
  out.frame = mesh.frame;
  for (std::size_t c = 0; c < mesh.cells.size(); ++c) {
    const std::int32_t l = mesh.labels[c];
    if (l < 0 || l > kMaxLabel || !label_selected(keep, static_cast<Label>(l))) continue;
    out.cells.push_back(mesh.cells[c]);
    out.labels.push_back(l);
  }
  return out;
}

std::string label_list_text(const std::vector<LabelSpan>& keep) {
  std::string s;
  for (const auto& k : keep) {
    if (!s.empty()) s += ",";
    s += k.range ? fmt::format("{}-{}", k.first, k.last) : fmt::format("{}", k.first);
  }
  return s;
}

template Result<LabelImage<2>> select_labels(const LabelImage<2>&, const std::vector<LabelSpan>&, Label);
template Result<LabelImage<3>> select_labels(const LabelImage<3>&, const std::vector<LabelSpan>&, Label);
template Mesh<2> select_cells(const Mesh<2>&, const std::vector<LabelSpan>&);
template Mesh<3> select_cells(const Mesh<3>&, const std::vector<LabelSpan>&);

}  // namespace hord
