#include <fmt/format.h>
#include <fmt/ranges.h>

#include <map>
#include <set>

#include "hord/topology.hpp"

namespace hord {

namespace {
std::string describe(const ComplexInvariants& c) {
  return fmt::format("{} component{} (χ {})", c.components(), c.components() == 1 ? "" : "s", fmt::join(c.euler, ", "));
}
}  // namespace

std::vector<std::string> compare_topology(const TopologyInvariants& image, const TopologyInvariants& mesh) {
  std::vector<std::string> out;
  std::map<std::int32_t, const MaterialTopology*> im, me;
  for (const auto& m : image.materials) im[m.label] = &m;
  for (const auto& m : mesh.materials) me[m.label] = &m;
  for (const auto& [l, m] : im) {
    auto it = me.find(l);
    if (it == me.end()) {
      out.push_back(fmt::format("material {}: in the image ({} voxels) but not in the mesh", l, m->cells));
      continue;
    }
    if (!(m->region == it->second->region))
      out.push_back(fmt::format("material {}: region has {} in the image, {} in the mesh", l, describe(m->region),
                                describe(it->second->region)));
    if (!(m->boundary == it->second->boundary))
      out.push_back(fmt::format("material {}: boundary has {} in the image, {} in the mesh", l, describe(m->boundary),
                                describe(it->second->boundary)));
  }
  for (const auto& [l, m] : me)
    if (!im.count(l)) out.push_back(fmt::format("material {}: in the mesh ({} cells) but not in the image", l, m->cells));

  std::map<std::pair<std::int32_t, std::int32_t>, const InterfaceTopology*> ii, mi;
  for (const auto& t : image.interfaces) ii[{t.a, t.b}] = &t;
  for (const auto& t : mesh.interfaces) mi[{t.a, t.b}] = &t;
  for (const auto& [k, t] : ii) {
    auto it = mi.find(k);
    if (it == mi.end()) {
      out.push_back(fmt::format("interface {}|{}: in the image ({}) but not in the mesh", k.first, k.second, describe(t->complex)));
      continue;
    }
    if (!(t->complex == it->second->complex))
      out.push_back(fmt::format("interface {}|{}: {} in the image, {} in the mesh", k.first, k.second, describe(t->complex),
                                describe(it->second->complex)));
  }
  for (const auto& [k, t] : mi)
    if (!ii.count(k))
      out.push_back(fmt::format("interface {}|{}: in the mesh ({}) but not in the image", k.first, k.second, describe(t->complex)));
  return out;
}

std::set<std::int32_t> mismatched_labels(const TopologyInvariants& image, const TopologyInvariants& mesh) {
  std::set<std::int32_t> bad;
  std::map<std::int32_t, const MaterialTopology*> im, me;
  for (const auto& x : image.materials) im[x.label] = &x;
  for (const auto& x : mesh.materials) me[x.label] = &x;
  for (const auto& [l, x] : im)
    if (!me.count(l) || !(x->region == me[l]->region) || !(x->boundary == me[l]->boundary)) bad.insert(l);
  for (const auto& [l, x] : me)
    if (!im.count(l)) bad.insert(l);
  std::map<std::pair<std::int32_t, std::int32_t>, const InterfaceTopology*> ii, mi;
  for (const auto& x : image.interfaces) ii[{x.a, x.b}] = &x;
  for (const auto& x : mesh.interfaces) mi[{x.a, x.b}] = &x;
  for (const auto& [k, x] : ii)
    if (!mi.count(k) || !(x->complex == mi[k]->complex)) bad.insert(k.first), bad.insert(k.second);
  for (const auto& [k, x] : mi)
    if (!ii.count(k)) bad.insert(k.first), bad.insert(k.second);
  return bad;
}

}  // namespace hord
