#include "intrinsic/solver/stroke_guided.hpp"

#include <algorithm>
#include <utility>

#include "intrinsic/strokes/rasterize.hpp"

namespace intrinsic::solver {

std::string StrokeGuidedResult::brief() const {
  std::string text = result.summary.brief();
  for (std::size_t k = 0; k < fills.size(); ++k) text += (k == 0 ? "; fill: " : " | ") + fills[k].brief();
  return text;
}

StrokeGuidedResult decompose_with_strokes(IntrinsicSolver& solver, IntrinsicProblem problem,
                                          const std::vector<io::Stroke>& strokes,
                                          const strokes::FloodFillOptions& fill) {
  fill.validate();
  problem.strokes = strokes::rasterize(strokes, problem.width(), problem.height());
  problem.validate();
  StrokeGuidedResult out;
  const bool any_fill = std::any_of(strokes.begin(), strokes.end(), [](const io::Stroke& s) { return s.fill; });
  if (any_fill) {
    // The first pass: the fill follows reflectance, which only a decomposition tells apart from
    // shading.
    const IntrinsicResult first = solver.solve(problem);
    strokes::StrokeMap& map = problem.strokes;
    for (std::size_t k = 0; k < strokes.size(); ++k) {
      if (!strokes[k].fill) continue;
      const auto id = static_cast<std::uint8_t>(k + 1);
      out.fills.push_back(strokes::flood_fill(map.id, id, first.albedo, fill, problem.mask));
      if (out.fills.back().filled == 0) continue;
      for (int y = 0; y < map.height(); ++y)
        for (int x = 0; x < map.width(); ++x)
          if (map.id(x, y) == id) map.weight(x, y) = std::max(map.weight(x, y), strokes::region_weight(map.id, x, y));
    }
  }
  solver.solve(problem, out.result);
  out.strokes = std::move(problem.strokes);
  return out;
}

StrokeGuidedResult decompose_with_strokes(IntrinsicProblem problem, const std::vector<io::Stroke>& strokes,
                                          const IntrinsicOptions& options, const strokes::FloodFillOptions& fill) {
  IntrinsicSolver solver(options);
  return decompose_with_strokes(solver, std::move(problem), strokes, fill);
}

}  // namespace intrinsic::solver
