#pragma once

#include <string>
#include <vector>

#include "intrinsic/io/stroke_file.hpp"
#include "intrinsic/solver/intrinsic_options.hpp"
#include "intrinsic/solver/intrinsic_problem.hpp"
#include "intrinsic/solver/intrinsic_solver.hpp"
#include "intrinsic/strokes/flood_fill.hpp"
#include "intrinsic/strokes/stroke_map.hpp"

namespace intrinsic::solver {

struct StrokeGuidedResult {
  IntrinsicResult result;         // the decomposition under every stroke, fill strokes extended
  strokes::StrokeMap strokes;     // the stroke map that decomposition was solved with
  // One per stroke with fill = true, in stroke order (empty when no stroke asks to fill).
  std::vector<strokes::FloodFillSummary> fills;

  // The solve's brief, then "; fill: <stroke 1's brief> | ..." when strokes were filled.
  std::string brief() const;
};

// A single image decomposed under user strokes, `fill` included (docs/strokes.md). The strokes
// are rasterised as drawn (strokes::rasterize, every stroke kept, stroke k getting id k + 1),
// replacing problem.strokes. Without a fill stroke that map is solved once. Otherwise the image
// is first decomposed under it; then each fill stroke in turn grows from its pixels in the map
// by strokes::flood_fill (8-neighbourhood, `fill`'s epsilon) over the first result's albedo,
// into pixels no stroke holds and that problem.mask (if any) solves; the grown stroke's pixels
// take the larger of their rasterised weight and region_weight over the grown region (the
// fall-off of scribble regions, eq. 7); and the image is decomposed again under the extended
// map. Throws InvalidArgument for a bad problem, stroke or option (naming it).
StrokeGuidedResult decompose_with_strokes(IntrinsicSolver& solver, IntrinsicProblem problem,
                                          const std::vector<io::Stroke>& strokes,
                                          const strokes::FloodFillOptions& fill = {});
// The same with a solver of `options`.
StrokeGuidedResult decompose_with_strokes(IntrinsicProblem problem, const std::vector<io::Stroke>& strokes,
                                          const IntrinsicOptions& options = {},
                                          const strokes::FloodFillOptions& fill = {});

}  // namespace intrinsic::solver
