// The refinement loop of HORD §3.1: split until every leaf satisfies the cell
// conditions (analysis.hpp) and the surface satisfies both one-sided Hausdorff
// bounds for every material; then the surface is final.
#pragma once
#include <functional>
#include <limits>
#include <string>
#include <vector>

#include "check/fidelity_reference.hpp"
#include "fill/fill.hpp"
#include "hord/iso_grid.hpp"
#include "hord/topology.hpp"
#include "octree/label_summary.hpp"
#include "surface/analysis.hpp"
#include "surface/place_root.hpp"
#include "surface/surface_build.hpp"

namespace hord::surface {

struct RefineOptions {
  double h_im = 1.0, h_mi = 1.0;  // in iso voxels
  Label background = 0;
  double certify_tolerance = 1e-3;
  bool native = true;  // certify against the native voxels (false: the isotropic resampling, for tests)
  int max_rounds = 1000;
  // Element-size bound: no filled leaf above this level (-1: none); with
  // bound_background also the background's leaves (when they are output).
  int max_leaf_level = -1;
  bool bound_background = false;
  // The same bound in iso voxels, for the fill's long diagonals (infinity: none).
  double max_edge = std::numeric_limits<double>::infinity();
  // > 0: the user gave the bounds in world units (--mm), this many per iso
  // voxel; messages then speak in world units.
  double world_unit = 0;
  // Fidelity rounds after the first check only what the refinement changed
  // (FidelityMemo); false checks everything every round (for tests).
  bool incremental_fidelity = true;
  // After a fidelity round that split fewer than this fraction of the leaves,
  // the next round frees the analysis's edges before building the surface (it
  // is likely the last; if not, the round after analyses in full). 1 frees
  // them after any fidelity round, 0 never (for tests: the trees agree).
  double release_edges_below = 1e-3;
  // Verify the whole fill's topology against the image's before returning
  // (and refine where it differs). False leaves it to the caller: hord mesh
  // checks the final mesh anyway, and meshes again with it on if that check
  // finds a mismatch (MeshOptions::topology_verification).
  bool verify_topology = true;
  std::function<void(const std::string&, double)> progress;
};

struct RefineStats {
  int rounds = 0;
  std::int64_t topology_splits = 0, fidelity_splits = 0, material_splits = 0, balance_splits = 0, verification_splits = 0,
               size_splits = 0;
  SplitReasons reasons;  // accumulated over rounds
  std::vector<std::pair<std::string, double>> seconds;
};

struct Refined {
  const IsoGrid<3>* grid = nullptr;
  RootedGrid<3> rooted;
  LinearTree<3> tree;
  Analysis analysis;
  LatticeSurface surface;
  RefineStats stats;
  detail::FidelityReference<3> reference;  // what fidelity was certified against (decimation keeps it)
  // The fill of the final tree without the background (what hord mesh fills
  // by default), built by the last topology verification.
  fill::LatticeTets fill;
  TopologyInvariants image_topology;  // of the native voxels (the iso grid's too), which refinement matched
  double fill_max_edge = std::numeric_limits<double>::infinity();  // the bound that fill was made for
};


Refined refine(const IsoGrid<3>& grid, const RefineOptions& options);

// The refinement options for user options O (MeshOptions, SurfaceOptions:
// h_im, h_mi, mm, background, progress): bounds in iso voxels.
template <class O, int D>
RefineOptions refine_options(const O& o, const IsoGrid<D>& iso) {
  RefineOptions ro;
  const double unit = o.mm ? iso.cell : 1.0;
  ro.h_im = o.h_im / unit;
  ro.h_mi = o.h_mi / unit;
  ro.background = o.background;
  ro.world_unit = o.mm ? unit : 0.0;
  ro.progress = o.progress;
  return ro;
}

// u-space coordinates of a lattice point.
Vec<3> lattice_to_u(const RootedGrid<3>& g, const Lattice<3>& p);

}  // namespace hord::surface
