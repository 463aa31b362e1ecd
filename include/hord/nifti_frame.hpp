// The two world transforms of a NIfTI-1 header (qform and sform).
//
// A NIfTI file may carry both, and they may disagree: FSL and nibabel use the
// sform when it is set, while ITK (hence 3D Slicer and hord by default) has
// its own rule, which for some files picks the qform. The same image then
// lands in different places. hord reads frames with ITK; these helpers read the
// two transforms from the header (ITK does not expose them), so that callers
// can say which one was used and by how much they differ, and can choose one
// (`--nifti-frame qform|sform`).
#pragma once
#include <array>
#include <cstdint>
#include <optional>
#include <string>

#include "hord/error.hpp"
#include "hord/image.hpp"

namespace hord {

// A voxel-index -> world affine of the header: 3 rows (x, y, z) of 4 (three
// columns for the index axes, then the translation), in NIfTI's own RAS+
// convention, millimetres (as FSL and nibabel report it).
using NiftiAffine = std::array<double, 12>;

struct NiftiTransforms {
  std::array<std::int64_t, 3> dims{1, 1, 1};  // voxels along the three spatial axes
  int qform_code = 0, sform_code = 0;          // 0 = not set
  NiftiAffine qform{}, sform{};                // meaningful only when their code is > 0
  bool both_set() const { return qform_code > 0 && sform_code > 0; }
  // Largest distance between where the two transforms put the centre of a
  // corner voxel of the image, in mm; 0 unless both are set.
  double corner_distance_mm() const;
  // Both set and more than 1e-3 of the smallest voxel size apart.
  bool disagree() const;
};

// The transforms of a NIfTI-1 file (.nii or .nii.gz), or nullopt when `path`
// is not a single-file NIfTI-1 file. Errors (unreadable file) name the path.
Result<std::optional<NiftiTransforms>> read_nifti_transforms(const std::string& path);

// An affine as a hord frame in ITK's LPS convention (x and y negated):
// spacing = column lengths, direction = normalised columns, origin = the
// translation. An error when the columns are not orthogonal (a shear or a
// singular matrix: hord's frames are rigid).
Result<Frame<3>> frame_of_nifti_affine(const NiftiAffine& affine);

// Where the two frames put the centres of the image's corner voxels: the
// largest distance, in world units.
double corner_distance(const Frame<3>& a, const Frame<3>& b, const std::array<std::int64_t, 3>& dims);

// "origin (x, y, z) mm, axes [..], [..], [..]" (RAS, as in the file).
std::string nifti_affine_text(const NiftiAffine& affine);

const char* nifti_xform_name(int code);  // "scanner", "aligned", "talairach", "mni_152", "template", "unknown"

}  // namespace hord
