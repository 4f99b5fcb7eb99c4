#include "intrinsic/solver/baselines.hpp"

#include <Eigen/Sparse>
#include <Eigen/SparseCholesky>

#include <algorithm>
#include <chrono>
#include <cmath>

#include "intrinsic/core/color.hpp"
#include "intrinsic/core/error.hpp"
#include "intrinsic/core/timer.hpp"
#include "albedo_normalisation.hpp"

namespace intrinsic::solver {
namespace {

using Clock = std::chrono::steady_clock;

std::vector<std::uint8_t> solved_pixels(const IntrinsicProblem& problem) {
  std::vector<std::uint8_t> solved(problem.image.pixel_count(), 1);
  if (!problem.mask.empty())
    for (std::size_t k = 0; k < solved.size(); ++k) solved[k] = problem.mask.data()[k] > 0.5f;
  return solved;
}

// Fills the result from per-pixel grey log-shading, with albedo = image / shading, then applies
// the albedo normalisation.
IntrinsicResult from_log_shading(const IntrinsicProblem& problem, const std::vector<std::uint8_t>& solved,
                                 std::vector<float> log_shading, float percentile) {
  const int w = problem.width(), h = problem.height();
  IntrinsicResult result;
  result.log = LogLayers(w, h);
  std::vector<float> max_log;
  for (std::size_t k = 0; k < solved.size(); ++k) {
    if (!solved[k]) log_shading[k] = 0.0f;
    for (int c = 0; c < 3; ++c) result.log.r[c][k] = safe_log(problem.image.data()[3 * k + c]) - log_shading[k];
    result.log.s[k] = log_shading[k];
    if (solved[k]) max_log.push_back(std::max({result.log.r[0][k], result.log.r[1][k], result.log.r[2][k]}));
  }
  if (!max_log.empty()) {
    const float shift = -detail::albedo_percentile_log(max_log, percentile);
    for (std::size_t k = 0; k < solved.size(); ++k) {
      if (!solved[k]) continue;
      for (int c = 0; c < 3; ++c) result.log.r[c][k] += shift;
      result.log.s[k] -= shift;
    }
    result.summary.scale_shift = shift;
  }
  result.albedo = result.log.albedo();
  result.shading = result.log.shading();
  for (std::size_t k = 0; k < solved.size(); ++k)
    if (!solved[k]) {
      for (int c = 0; c < 3; ++c) result.albedo.data()[3 * k + c] = std::max(0.0f, problem.image.data()[3 * k + c]);
      result.shading.data()[k] = 1.0f;
    }
  return result;
}

}  // namespace

void RetinexOptions::validate() const {
  require(std::isfinite(threshold_gray) && threshold_gray >= 0.0f, "RetinexOptions.threshold_gray must be >= 0");
  require(std::isfinite(threshold_color) && threshold_color >= 0.0f, "RetinexOptions.threshold_color must be >= 0");
  require(floor > 0.0f && floor < 1.0f, "RetinexOptions.floor must be in (0, 1)");
  require(normalize_percentile > 0.0f && normalize_percentile <= 1.0f,
          "RetinexOptions.normalize_percentile must be in (0, 1]");
}

IntrinsicResult constant_shading(const IntrinsicProblem& problem) {
  const Clock::time_point start = Clock::now();
  problem.validate();
  IntrinsicResult result = from_log_shading(problem, solved_pixels(problem),
                                            std::vector<float>(problem.image.pixel_count(), 0.0f), 1.0f);
  result.summary.total_seconds = seconds_since(start);
  return result;
}

IntrinsicResult color_retinex(const IntrinsicProblem& problem, const RetinexOptions& options) {
  const Clock::time_point start = Clock::now();
  problem.validate();
  options.validate();
  const int w = problem.width(), h = problem.height();
  const std::vector<std::uint8_t> solved = solved_pixels(problem);

  float peak = 0.0f;
  for (float v : problem.image.values())
    if (std::isfinite(v)) peak = std::max(peak, v);
  const float floor = std::max(options.floor * peak, kLogEpsilon);
  const std::size_t n = problem.image.pixel_count();
  std::vector<float> log_rgb(3 * n), log_grey(n);
  for (std::size_t k = 0; k < n; ++k) {
    float grey = 0.0f;
    for (int c = 0; c < 3; ++c) {
      const float v = problem.image.data()[3 * k + c];
      const float clipped = std::isfinite(v) ? std::max(v, floor) : floor;
      log_rgb[3 * k + c] = std::log(clipped);
      grey += clipped / 3.0f;
    }
    log_grey[k] = std::log(grey);
  }

  // Unknown index per solved pixel.
  std::vector<int> index(n, -1);
  int unknowns = 0;
  for (std::size_t k = 0; k < n; ++k)
    if (solved[k]) index[k] = unknowns++;
  std::vector<float> log_shading(n, 0.0f);
  if (unknowns == 0) return from_log_shading(problem, solved, log_shading, options.normalize_percentile);

  // Normal equations of min sum over edges (R(a) - R(b) - g_ab)^2, g the reflectance gradients.
  std::vector<Eigen::Triplet<double>> triplets;
  Eigen::VectorXd rhs = Eigen::VectorXd::Zero(unknowns);
  auto edge = [&](std::size_t a, std::size_t b) {
    if (index[a] < 0 || index[b] < 0) return;
    double grey_gradient = 0.0, chroma_norm2 = 0.0;
    double d[3];
    for (int c = 0; c < 3; ++c) d[c] = log_rgb[3 * a + c] - log_rgb[3 * b + c];
    grey_gradient = (d[0] + d[1] + d[2]) / 3.0;
    for (int c = 0; c < 3; ++c) chroma_norm2 += (d[c] - grey_gradient) * (d[c] - grey_gradient);
    const bool reflectance = std::sqrt(chroma_norm2) > options.threshold_color ||
                             std::abs(grey_gradient) > options.threshold_gray;
    const double g = reflectance ? log_grey[a] - log_grey[b] : 0.0;
    const int ia = index[a], ib = index[b];
    triplets.emplace_back(ia, ia, 1.0);
    triplets.emplace_back(ib, ib, 1.0);
    triplets.emplace_back(ia, ib, -1.0);
    triplets.emplace_back(ib, ia, -1.0);
    rhs[ia] += g;
    rhs[ib] -= g;
  };
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) {
      const std::size_t k = static_cast<std::size_t>(y) * w + x;
      if (x + 1 < w) edge(k, k + 1);
      if (y + 1 < h) edge(k, k + w);
    }
  // A tiny pull towards 0 fixes the free constant of each connected region.
  for (int i = 0; i < unknowns; ++i) triplets.emplace_back(i, i, 1e-8);
  Eigen::SparseMatrix<double> laplacian(unknowns, unknowns);
  laplacian.setFromTriplets(triplets.begin(), triplets.end());
  Eigen::SimplicialLDLT<Eigen::SparseMatrix<double>> solver(laplacian);
  if (solver.info() != Eigen::Success) throw Error("color_retinex: the Poisson system could not be factorised");
  const Eigen::VectorXd log_reflectance = solver.solve(rhs);
  for (std::size_t k = 0; k < n; ++k)
    if (index[k] >= 0) log_shading[k] = static_cast<float>(log_grey[k] - log_reflectance[index[k]]);

  IntrinsicResult result = from_log_shading(problem, solved, std::move(log_shading), options.normalize_percentile);
  result.summary.total_seconds = seconds_since(start);
  return result;
}

}  // namespace intrinsic::solver
