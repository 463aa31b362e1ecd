// The refinement loop of HORD §3.1 in 2D: split until every leaf satisfies the
// conditions of analysis_2d, the boundary is within both Hausdorff bounds for
// every material, and the filled mesh's topology (components and Euler
// characteristics of every material, material boundary and interface) equals
// the image's.
#pragma once
#include "surface/analysis_2d.hpp"
#include "surface/refine.hpp"

namespace hord::surface {

struct Refined2 {
  const IsoGrid<2>* grid = nullptr;
  RootedGrid<2> rooted;
  LinearTree<2> tree;
  Analysis2 analysis;
  LatticeSurface2 surface;
  RefineStats stats;  // reasons: materials, manifold, faces (= sides), cycle (= arcs)
  detail::FidelityReference<2> reference;  // what fidelity was certified against (decimation keeps it)
  TopologyInvariants image_topology;       // of the native voxels (the iso grid's too), which refinement matched
};

Refined2 refine_2d(const IsoGrid<2>& grid, const RefineOptions& options);

}  // namespace hord::surface
