// The octree (quadtree) root over an isotropic label grid.
#pragma once
#include "hord/iso_grid.hpp"
#include "octree/rooted_grid.hpp"

namespace hord::surface {

// A power of two enclosing every non-background cell plus a margin of at least
// max(margin, 1) cells on every side, the object centred. Throws Failure on an
// image holding only background or too large for the Morton keys.
template <int D>
octree::RootedGrid<D> place_root(const IsoGrid<D>& grid, Label background, double margin, int* root_level);

}  // namespace hord::surface
