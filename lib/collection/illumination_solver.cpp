#include "intrinsic/collection/illumination_solver.hpp"

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <memory>
#include <mutex>

#include "image_system.hpp"
#include "intrinsic/core/error.hpp"
#include "intrinsic/core/parallel.hpp"
#include "intrinsic/core/timer.hpp"

namespace intrinsic::collection {

GreyTarget parse_grey_target(std::string_view name) {
  if (name == "luminance") return GreyTarget::kLuminance;
  if (name == "single-image") return GreyTarget::kSingleImage;
  if (name == "shading-prior") return GreyTarget::kShadingPrior;
  throw InvalidArgument("unknown grey target '" + std::string(name) +
                        "': expected luminance, single-image or shading-prior");
}

void IlluminationOptions::validate() const {
  require(pairwise_weight >= 0.0, "IlluminationOptions.pairwise_weight must be >= 0");
  require(std::isfinite(pair_inlier_exponent) && pair_inlier_exponent >= 0.0,
          "IlluminationOptions.pair_inlier_exponent must be >= 0");
  require(smoothness_weight >= 0.0, "IlluminationOptions.smoothness_weight must be >= 0");
  require(grey_weight > 0.0, "IlluminationOptions.grey_weight must be > 0 (it makes each system definite)");
  require(coherence_weight >= 0.0, "IlluminationOptions.coherence_weight must be >= 0");
  require(epsilon >= 0.0, "IlluminationOptions.epsilon must be >= 0");
  require(sweeps >= 0, "IlluminationOptions.sweeps must be >= 0");
  require(min_radiance >= 0.0f, "IlluminationOptions.min_radiance must be >= 0");
  require(footprint_radius >= 0, "IlluminationOptions.footprint_radius must be >= 0");
  linear_solver.validate();
}

std::string IlluminationSummary::brief() const {
  char line[320];
  std::snprintf(line, sizeof line,
                "%zu pair terms, %zu coherence points, energy %.6g -> %.6g in %zu sweeps, %s%s, %zu pixels <= 0 "
                "set to the grey target",
                pairwise_terms, coherence_points, energy.empty() ? 0.0 : energy.front(),
                energy.empty() ? 0.0 : energy.back(), sweep_seconds.size(), direct ? "CHOLMOD" : "PCG",
                direct ? "" : (" (" + std::to_string(cg_iterations) + " iterations)").c_str(), non_positive_pixels);
  if (termination.type == TerminationType::kConvergence) return line;
  return std::string(line) + "; " + to_string(termination.type) + ": " + termination.message;
}

namespace {

using Clock = std::chrono::steady_clock;
constexpr std::size_t kParallelPixels = 16384;

double total_energy(const PhotoCollection& collection, const detail::CollectionTerms& terms,
                    const std::vector<std::unique_ptr<detail::ImageSystem>>& systems, std::span<const ImageF> illumination,
                    const detail::CoherenceMeans& means, const IlluminationOptions& options) {
  std::vector<double> single(collection.decomposed.size(), 0.0);
  const auto photos = [&](std::int64_t first, std::int64_t last) {
    for (std::int64_t k = first; k < last; ++k) single[k] = systems[k]->single_image_energy(illumination[k]);
  };
  if (!illumination.empty() && illumination.front().pixel_count() >= kParallelPixels)
    parallel_for(static_cast<std::int64_t>(single.size()), photos, 1);
  else photos(0, static_cast<std::int64_t>(single.size()));
  double energy = coherence_energy(terms, means, options.coherence_weight);
  for (const double e : single) energy += e;
  return energy;
}

void check_illumination(const PhotoCollection& collection, std::span<const ImageF> illumination) {
  require(illumination.size() == collection.decomposed.size(), "illumination: one image per decomposed photo expected");
  for (std::size_t k = 0; k < illumination.size(); ++k)
    require(illumination[k].channels() == 3 && illumination[k].same_size(collection.photos[collection.decomposed[k]].radiance),
            "illumination " + std::to_string(k) + ": must be 3-channel at its photo's size");
}

}  // namespace

IlluminationResult solve_illumination(const PhotoCollection& collection, std::span<const int> points,
                                      std::span<const PairRatio> ratios, const IlluminationOptions& options,
                                      const ProgressCallback& progress) {
  options.validate();
  collection.validate();
  const std::size_t images = collection.decomposed.size();
  std::mutex progress_mutex;  // the callback is called from worker threads, one call at a time
  const auto report = [&](const std::string& stage, std::size_t done) {
    if (!progress) return;
    const std::lock_guard<std::mutex> lock(progress_mutex);
    progress(stage, done, images);
  };
  IlluminationResult result;
  IlluminationSummary& summary = result.summary;

  Clock::time_point start = Clock::now();
  const detail::CollectionTerms terms = detail::build_terms(collection, points, ratios, options);
  for (const auto& list : terms.pairs) summary.pairwise_terms += list.size();
  summary.coherence_points = terms.coherence.size();
  summary.coherence_terms = terms.coherence_terms;
  std::vector<std::unique_ptr<detail::ImageSystem>> systems(images);
  detail::FactorBudget budget(options.linear_solver.max_factor_bytes);
  report("setup", 0);
  parallel_for(
      static_cast<std::int64_t>(images),
      [&](std::int64_t first, std::int64_t last) {
        for (std::int64_t k = first; k < last; ++k)
          systems[k] = std::make_unique<detail::ImageSystem>(collection.photos[collection.decomposed[k]],
                                                             static_cast<int>(k), terms, options, &budget);
      },
      1);
  summary.direct = images > 0 && systems.front()->direct();
  summary.setup_seconds = seconds_since(start);

  // Initialisation: the photos are independent.
  start = Clock::now();
  result.illumination.resize(images);
  std::atomic<std::size_t> done{0};
  report("init", 0);
  parallel_for(
      static_cast<std::int64_t>(images),
      [&](std::int64_t first, std::int64_t last) {
        for (std::int64_t k = first; k < last; ++k) {
          result.illumination[k] = systems[k]->solve_initial();
          report("init", ++done);
        }
      },
      1);
  detail::CoherenceMeans means(terms, result.illumination);
  summary.init_seconds = seconds_since(start);
  summary.energy.push_back(total_energy(collection, terms, systems, result.illumination, means, options));

  // Block Gauss–Seidel: one photo at a time with the latest values of the others (the photo's
  // solve uses the threads itself).
  for (int sweep = 0; sweep < options.sweeps; ++sweep) {
    start = Clock::now();
    const std::string stage = "sweep " + std::to_string(sweep + 1);
    report(stage, 0);
    for (std::size_t k = 0; k < images; ++k) {
      systems[k]->solve_sweep(result.illumination, means);
      report(stage, k + 1);
    }
    summary.sweep_seconds.push_back(seconds_since(start));
    summary.energy.push_back(total_energy(collection, terms, systems, result.illumination, means, options));
  }
  for (const auto& system : systems) {
    summary.cg_iterations += system->cg_iterations();
    summary.termination.merge(system->termination());
  }
  // The energy does not keep S positive: at silhouettes the matting Laplacian's local affine
  // model of S in the colour can overshoot to S <= 0, where image / S means nothing. The prior
  // decides there.
  for (std::size_t k = 0; k < images; ++k)
    summary.non_positive_pixels += systems[k]->replace_non_positive(result.illumination[k]);
  return result;
}

double illumination_energy(const PhotoCollection& collection, std::span<const int> points,
                           std::span<const PairRatio> ratios, std::span<const ImageF> illumination,
                           const IlluminationOptions& options) {
  options.validate();
  check_illumination(collection, illumination);
  const detail::CollectionTerms terms = detail::build_terms(collection, points, ratios, options);
  const detail::CoherenceMeans means(terms, illumination);
  double energy = coherence_energy(terms, means, options.coherence_weight);
  for (std::size_t k = 0; k < illumination.size(); ++k) {
    const ImageF& radiance = collection.photos[collection.decomposed[k]].radiance;
    const detail::SparseLower base = detail::base_matrix(radiance, options);
    const Eigen::VectorXd grey = detail::grey_target(collection.photos[collection.decomposed[k]], options.grey_target);
    for (int c = 0; c < 3; ++c) {
      const Eigen::VectorXd s = detail::channel_vector(illumination[k], c);
      Eigen::VectorXd y;
      detail::multiply_lower(base, s, y);
      energy += s.dot(y) - 2.0 * options.grey_weight * grey.dot(s) + options.grey_weight * grey.squaredNorm();
      energy += detail::pair_energy(terms.pairs[k], terms.footprints[k], illumination[k], c, options.pairwise_weight);
    }
  }
  return energy;
}

std::vector<ImageF> solve_illumination_jointly(const PhotoCollection& collection, std::span<const int> points,
                                               std::span<const PairRatio> ratios, const IlluminationOptions& options) {
  options.validate();
  collection.validate();
  const detail::CollectionTerms terms = detail::build_terms(collection, points, ratios, options);
  const std::size_t images = collection.decomposed.size();
  std::vector<Eigen::Index> offset(images + 1, 0);
  for (std::size_t k = 0; k < images; ++k)
    offset[k + 1] = offset[k] + static_cast<Eigen::Index>(collection.photos[collection.decomposed[k]].radiance.pixel_count());
  const Eigen::Index n = offset.back();

  std::vector<ImageF> illumination(images);
  std::vector<detail::SparseLower> bases(images);
  std::vector<Eigen::VectorXd> greys(images);
  for (std::size_t k = 0; k < images; ++k) {
    const ImageF& radiance = collection.photos[collection.decomposed[k]].radiance;
    bases[k] = detail::base_matrix(radiance, options);
    greys[k] = detail::grey_target(collection.photos[collection.decomposed[k]], options.grey_target);
    illumination[k] = ImageF(radiance.width(), radiance.height(), 3);
  }
  for (int c = 0; c < 3; ++c) {
    std::vector<Eigen::Triplet<double>> triplets;
    Eigen::VectorXd rhs(n);
    for (std::size_t k = 0; k < images; ++k) {
      for (int col = 0; col < bases[k].outerSize(); ++col)
        for (detail::SparseLower::InnerIterator it(bases[k], col); it; ++it)
          triplets.emplace_back(offset[k] + it.row(), offset[k] + it.col(), it.value());
      detail::add_pair_triplets(terms.pairs[k], terms.footprints[k], c, options.pairwise_weight, triplets, offset[k]);
      rhs.segment(offset[k], greys[k].size()) = options.grey_weight * greys[k];
    }
    // Eq. 14, every pair of photos of every point: w (I_m S_n − I_n S_m)².
    for (const detail::CoherencePoint& point : terms.coherence)
      for (std::size_t m = 0; m < point.size(); ++m)
        for (std::size_t k = m + 1; k < point.size(); ++k)
          detail::add_difference_triplets(terms.footprints[point[k].slot][point[k].point], point[m].radiance[c],
                                          &terms.footprints[point[m].slot][point[m].point], point[k].radiance[c],
                                          options.coherence_weight, triplets, offset[point[k].slot],
                                          offset[point[m].slot]);
    detail::SparseLower matrix(n, n);
    matrix.setFromTriplets(triplets.begin(), triplets.end());
    detail::CholeskyFactor factor;
    factor.factorize(matrix);
    const Eigen::VectorXd s = factor.solve(rhs);
    for (std::size_t k = 0; k < images; ++k)
      detail::set_channel(illumination[k], c, s.segment(offset[k], offset[k + 1] - offset[k]));
  }
  return illumination;
}

ImageF reflectance_from_illumination(const ImageF& radiance, const ImageF& illumination) {
  require(radiance.same_shape(illumination) && radiance.channels() == 3,
          "reflectance_from_illumination: radiance and illumination must be 3-channel images of one size");
  ImageF reflectance(radiance.width(), radiance.height(), 3);
  for (std::size_t i = 0; i < radiance.size(); ++i)
    reflectance.data()[i] = radiance.data()[i] / std::max(illumination.data()[i], 1e-4f);
  return reflectance;
}

}  // namespace intrinsic::collection
