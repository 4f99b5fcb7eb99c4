#include "intrinsic/collection/coherent_decomposition.hpp"

#include <chrono>
#include <cstdio>

#include "intrinsic/core/error.hpp"
#include "intrinsic/core/parallel.hpp"
#include "intrinsic/core/timer.hpp"

namespace intrinsic::collection {

void CoherentOptions::validate() const {
  normals.validate();
  resampling.validate();
  pairs.validate();
  ratios.validate();
  occlusion.validate();
  illumination.validate();
}

std::string CoherentSummary::brief() const {
  char line[320];
  std::snprintf(line, sizeof line,
                "Nd %zu, Nr %zu, Prec %zu, Psel %zu, Ccand %zu, Cpair %zu, Ccoher %zu; energy %.6g -> %.6g; %.2f s",
                counts.decomposed, counts.ratio_images, counts.reconstructed, counts.selected, counts.candidate_pairs,
                counts.reliable_pairs, counts.coherence, illumination.energy.empty() ? 0.0 : illumination.energy.front(),
                illumination.energy.empty() ? 0.0 : illumination.energy.back(), total_seconds);
  if (termination().type == TerminationType::kConvergence) return line;
  return std::string(line) + "; " + to_string(termination().type) + ": " + termination().message;
}

CoherentResult decompose_collection(const PhotoCollection& collection, const CoherentOptions& options,
                                    const ProgressCallback& progress) {
  options.validate();
  collection.validate();
  using Clock = std::chrono::steady_clock;
  const Clock::time_point begin = Clock::now();
  CoherentResult result;
  CoherentSummary& summary = result.summary;
  Clock::time_point start = Clock::now();
  const auto stage_done = [&](const char* name) {
    const Clock::time_point now = Clock::now();
    summary.stage_seconds.emplace_back(name, std::chrono::duration<double>(now - start).count());
    start = now;
  };
  const auto announce = [&](const char* stage) {
    if (progress) progress(stage, 0, 1);
  };

  announce("normals");
  result.normals = estimate_normals(collection, options.normals);
  stage_done("normals");

  announce("resampling");
  summary.resampling = resample_points(collection, options.resampling);
  const std::vector<int>& selected = summary.resampling.selected;
  stage_done("resampling");

  announce("pair sampling");
  const PairSamplingResult candidates = sample_candidate_pairs(collection.points, result.normals, selected, options.pairs);
  summary.grid_cells = candidates.grid_cells;
  summary.scene_extent = candidates.scene_extent;
  stage_done("pair sampling");

  std::vector<float> alpha;
  if (options.ambient_occlusion) {
    announce("ambient occlusion");
    alpha = ambient_occlusion(collection.points, result.normals, options.occlusion);
    stage_done("ambient occlusion");
  }

  announce("reflectance ratios");
  RatioResult ratios = estimate_reflectance_ratios(collection, candidates.pairs, alpha, options.ratios);
  summary.pairs_rejected_too_few = ratios.rejected_too_few;
  summary.pairs_rejected_spread = ratios.rejected_spread;
  result.ratios = std::move(ratios.reliable);
  stage_done("reflectance ratios");

  IlluminationResult illumination =
      solve_illumination(collection, selected, result.ratios, options.illumination, progress);
  summary.illumination = illumination.summary;
  summary.stage_seconds.emplace_back("illumination setup", illumination.summary.setup_seconds);
  summary.stage_seconds.emplace_back("illumination init", illumination.summary.init_seconds);
  for (std::size_t s = 0; s < illumination.summary.sweep_seconds.size(); ++s)
    summary.stage_seconds.emplace_back("sweep " + std::to_string(s + 1), illumination.summary.sweep_seconds[s]);
  start = Clock::now();
  result.illumination = std::move(illumination.illumination);

  result.albedo.resize(result.illumination.size());
  parallel_for(
      static_cast<std::int64_t>(result.albedo.size()),
      [&](std::int64_t first, std::int64_t last) {
        for (std::int64_t k = first; k < last; ++k)
          result.albedo[k] =
              reflectance_from_illumination(collection.photos[collection.decomposed[k]].radiance, result.illumination[k]);
      },
      1);
  stage_done("reflectance");

  summary.counts.decomposed = collection.decomposed.size();
  summary.counts.ratio_images = collection.photos.size();
  summary.counts.reconstructed = collection.points.size();
  summary.counts.selected = selected.size();
  summary.counts.candidate_pairs = candidates.pairs.size();
  summary.counts.reliable_pairs = result.ratios.size();
  summary.counts.coherence = illumination.summary.coherence_points;
  summary.total_seconds = seconds_since(begin);
  return result;
}

}  // namespace intrinsic::collection
