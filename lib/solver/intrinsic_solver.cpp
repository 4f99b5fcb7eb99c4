#include "intrinsic/solver/intrinsic_solver.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>

#include "intrinsic/core/parallel.hpp"
#include "intrinsic/core/pyramid.hpp"
#include "intrinsic/core/timer.hpp"
#include "albedo_normalisation.hpp"
#include "quadratic_system.hpp"

namespace intrinsic::solver {
namespace {

using Clock = std::chrono::steady_clock;

// r = i (or the model where it is trusted), s = mean over channels of i - r.
void initialise(const IntrinsicEnergy& energy, LogLayers& layers) {
  if (layers.width != energy.width() || layers.height != energy.height()) layers = LogLayers(energy.width(), energy.height());
  const auto& li = energy.log_image();
  for (std::size_t k = 0; k < layers.size(); ++k) {
    const bool use_model = energy.has_model() && energy.model_confidence()[k] > 0.0f;
    float residual = 0.0f;
    for (int c = 0; c < 3; ++c) {
      layers.r[c][k] = use_model ? energy.model()[c][k] : li[c][k];
      residual += li[c][k] - layers.r[c][k];
    }
    layers.s[k] = residual / 3.0f;
  }
}

// The shift c that puts the given percentile of the solved pixels' max albedo channel at 1.
double normalising_shift(const IntrinsicEnergy& energy, const LogLayers& layers, float percentile) {
  std::vector<float> max_log;
  max_log.reserve(layers.size());
  for (std::size_t k = 0; k < layers.size(); ++k)
    if (energy.fit_weight()[k] > 0.0f)
      max_log.push_back(std::max({layers.r[0][k], layers.r[1][k], layers.r[2][k]}));
  if (max_log.empty()) return 0.0;
  return -static_cast<double>(detail::albedo_percentile_log(max_log, percentile));
}

}  // namespace

std::string IntrinsicSummary::brief() const {
  int irls = 0, pcg = 0;
  if (!levels.empty()) irls = levels.back().irls_iterations;
  if (!levels.empty() && irls > 0) pcg = levels.back().pcg_iterations / irls;
  char text[160];
  std::snprintf(text, sizeof text, "%zu levels, %dx%d IRLS/PCG, E %.4g -> %.4g, %.1f ms", levels.size(), irls,
                pcg, initial_energy.total, final_energy.total, 1000.0 * total_seconds);
  if (non_finite_pixels == 0) return text;
  return std::string(text) + ", " + std::to_string(non_finite_pixels) + " non-finite pixels read as black";
}

// Everything one pyramid level needs, kept between calls so that a stream of same-sized frames
// reuses the storage.
struct IntrinsicSolver::Workspace {
  struct Level {
    IntrinsicProblem problem;  // the downsampled problem (unused at level 0: the caller's)
    IntrinsicEnergy energy;
    IntrinsicEnergy::Auxiliaries aux;
    LogLayers layers;
    detail::QuadraticSystem system;
    detail::PaddedLayers unknowns;
  };
  std::vector<Level> levels;
  LogLayers initial;  // the finest level's initialisation, for the summary's initial energy
};

IntrinsicSolver::IntrinsicSolver(IntrinsicOptions options)
    : options_(std::move(options)), workspace_(std::make_unique<Workspace>()) {
  options_.validate();
}
IntrinsicSolver::~IntrinsicSolver() = default;
IntrinsicSolver::IntrinsicSolver(IntrinsicSolver&&) noexcept = default;
IntrinsicSolver& IntrinsicSolver::operator=(IntrinsicSolver&&) noexcept = default;

IntrinsicProblem downsample(const IntrinsicProblem& problem) {
  IntrinsicProblem out;
  downsample(problem, out);
  return out;
}

void downsample(const IntrinsicProblem& problem, IntrinsicProblem& out) {
  intrinsic::downsample(problem.image, PyramidFilter::kBox, out.image);
  out.mask = ImageF();
  if (!problem.mask.empty()) {
    out.mask = intrinsic::downsample(problem.mask, PyramidFilter::kBox);
    for (float& v : out.mask.values()) v = v > 0.5f ? 1.0f : 0.0f;
  }
  out.strokes = problem.strokes.empty() ? strokes::StrokeMap() : strokes::downsample(problem.strokes);
  out.reflectance_model = ImageF();
  out.model_confidence = ImageF();
  if (!problem.model_confidence.empty()) {
    out.reflectance_model = intrinsic::downsample(problem.reflectance_model, PyramidFilter::kBox);
    out.model_confidence = intrinsic::downsample(problem.model_confidence, PyramidFilter::kBox);
  }
}

IntrinsicResult IntrinsicSolver::solve(const IntrinsicProblem& problem) {
  IntrinsicResult result;
  solve(problem, result);
  return result;
}

void IntrinsicSolver::solve(const IntrinsicProblem& problem, IntrinsicResult& result) {
  const Clock::time_point start = Clock::now();
  problem.validate();
  const IntrinsicOptions& o = options_;

  // The pyramid: level 0 is the caller's problem, each further one half the previous.
  int level_count = 1;
  for (int w = problem.width(), h = problem.height(); level_count < o.levels; ++level_count) {
    w /= 2, h /= 2;
    if (w < o.min_level_side || h < o.min_level_side) break;
  }
  auto& levels = workspace_->levels;
  if (static_cast<int>(levels.size()) < level_count) levels.resize(static_cast<std::size_t>(level_count));
  std::vector<const IntrinsicProblem*> pyramid{&problem};
  for (int level = 1; level < level_count; ++level) {
    downsample(*pyramid.back(), levels[static_cast<std::size_t>(level)].problem);
    pyramid.push_back(&levels[static_cast<std::size_t>(level)].problem);
  }

  result.summary = IntrinsicSummary();
  for (int level = static_cast<int>(pyramid.size()) - 1; level >= 0; --level) {
    const Clock::time_point level_start = Clock::now();
    Workspace::Level& ws = levels[static_cast<std::size_t>(level)];
    IntrinsicEnergy& energy = ws.energy;
    energy.reset(*pyramid[static_cast<std::size_t>(level)], o);
    LogLayers& layers = ws.layers;
    if (level == static_cast<int>(pyramid.size()) - 1) {
      initialise(energy, layers);
    } else {
      levels[static_cast<std::size_t>(level) + 1].layers.resize_into(energy.width(), energy.height(), layers);
    }
    if (level == 0) {
      result.summary.non_finite_pixels = energy.non_finite_pixels();
      initialise(energy, workspace_->initial);
      result.summary.initial_energy = energy.evaluate(workspace_->initial);
    }

    LevelSummary summary;
    summary.width = energy.width();
    summary.height = energy.height();
    if (o.trace_energy) summary.energy_before = energy.evaluate(layers);
    ws.unknowns.load(layers);
    for (int it = 0; it < o.irls_iterations; ++it) {
      // Flip-flop (section 6.2): auxiliaries in closed form, then the sparse IRLS step.
      energy.optimal_auxiliaries(layers, ws.aux);
      detail::assemble(energy, layers, ws.aux, ws.system);
      detail::schwarz_sweep(ws.system, ws.unknowns, o.tile_size, o.pcg_iterations, (it % 2) * o.tile_size / 2);
      if (o.auxiliary_update == AuxiliaryUpdate::kFlipFlopWithStrokeCorrection)
        detail::correct_strokes(ws.system, energy, ws.aux, ws.unknowns);
      ws.unknowns.store(layers);
      ++summary.irls_iterations;
      summary.pcg_iterations += o.pcg_iterations;
    }
    if (o.trace_energy) summary.energy_after = energy.evaluate(layers);
    summary.seconds = seconds_since(level_start);
    result.summary.levels.push_back(summary);
  }

  const IntrinsicEnergy& energy = levels.front().energy;
  LogLayers& layers = levels.front().layers;
  if (energy.scale_is_free()) {
    const double shift = normalising_shift(energy, layers, o.normalize_percentile);
    for (std::size_t k = 0; k < layers.size(); ++k) {
      for (int c = 0; c < 3; ++c) layers.r[c][k] += static_cast<float>(shift);
      layers.s[k] -= static_cast<float>(shift);
    }
    result.summary.scale_shift = shift;
  }
  result.summary.final_energy = energy.evaluate(layers);
  result.albedo.reshape(layers.width, layers.height, 3);
  result.shading.reshape(layers.width, layers.height, 1);
  parallel_for(static_cast<std::int64_t>(layers.size()), [&](std::int64_t k0, std::int64_t k1) {
    for (auto k = static_cast<std::size_t>(k0); k < static_cast<std::size_t>(k1); ++k) {
      if (energy.solved()[k]) {
        for (int c = 0; c < 3; ++c) result.albedo.data()[3 * k + c] = std::exp(layers.r[c][k]);
        result.shading.data()[k] = std::exp(layers.s[k]);
      } else {
        // Unsolved pixels keep the input as albedo under unit shading.
        for (int c = 0; c < 3; ++c) result.albedo.data()[3 * k + c] = std::max(0.0f, problem.image.data()[3 * k + c]);
        result.shading.data()[k] = 1.0f;
      }
    }
  });
  // Hand the finest layers over rather than copying them; the workspace gets the caller's old
  // storage back, which the next frame overwrites.
  std::swap(result.log, layers);
  result.summary.total_seconds = seconds_since(start);
}

IntrinsicResult decompose(const IntrinsicProblem& problem, const IntrinsicOptions& options) {
  return IntrinsicSolver(options).solve(problem);
}

}  // namespace intrinsic::solver
