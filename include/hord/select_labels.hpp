// Label selection (`--labels 3,7,12`, `--labels 1-40`, mixed lists): only the
// selected materials are meshed or checked; every other label counts as
// outside (the background), so the guarantees refer to the selected labels.
#pragma once
#include <string>
#include <vector>

#include "hord/error.hpp"
#include "hord/image.hpp"
#include "hord/mesh.hpp"

namespace hord {

// One item of a label list: a single label (first == last, `range` false) or
// an inclusive range "first-last".
struct LabelSpan {
  Label first = 0, last = 0;
  bool range = false;
};

// Parses "3,7,12", "1-40" or "1-40,45,50-52" (blanks around items allowed).
// Labels are integers in 0..65535; a range needs first <= last. Errors name
// the offending item: "--labels 3,x: 'x' is not a label or a range A-B".
Result<std::vector<LabelSpan>> parse_label_list(const std::string& spec);

// True when `label` lies in one of the spans.
bool label_selected(const std::vector<LabelSpan>& keep, Label label);

// The image with every voxel whose label is not selected set to `background`.
// Errors: an empty selection; a single label that does not occur in the image
// ("label 12 is not in the image"); a range none of whose labels occurs in the
// image; the background label itself among the single labels (it is never
// meshed: choose another with --background). A range may cover the
// background and absent labels: they are skipped.
template <int D>
Result<LabelImage<D>> select_labels(const LabelImage<D>& image, const std::vector<LabelSpan>& keep, Label background);

// The mesh without the cells whose label is not selected (they become outside,
// as in the image). Points are kept, so indices do not change.
template <int D>
Mesh<D> select_cells(const Mesh<D>& mesh, const std::vector<LabelSpan>& keep);

// "3,7,12,1-40": the list as parse_label_list reads it, for reports.
std::string label_list_text(const std::vector<LabelSpan>& keep);

}  // namespace hord
