#include "intrinsic/collection/illumination_solver.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <string>

#include "collection/scene_fixture.hpp"
#include "intrinsic/core/error.hpp"
#include "intrinsic/core/parallel.hpp"
#include "intrinsic/collection/pair_sampling.hpp"
#include "intrinsic/collection/point_normals.hpp"
#include "intrinsic/collection/point_resampling.hpp"
#include "support/test_support.hpp"

namespace intrinsic::collection {
namespace {

using test::CollectionSpec;
using test::render_collection;

struct Problem {
  PhotoCollection collection;
  std::vector<int> points;
  std::vector<PairRatio> ratios;
};

Problem make_problem(const CollectionSpec& spec, std::vector<int> decomposed) {
  const auto rendered = render_collection(spec);
  Problem problem{rendered.collection(std::move(decomposed)), {}, {}};
  problem.points = resample_points(problem.collection).selected;
  const auto normals = estimate_normals(problem.collection);
  const auto pairs = sample_candidate_pairs(problem.collection.points, normals, problem.points);
  problem.ratios = estimate_reflectance_ratios(problem.collection, pairs.pairs).reliable;
  return problem;
}

CollectionSpec tiny_spec() {
  CollectionSpec spec;
  spec.photos = 6;
  spec.width = 40;
  spec.height = 30;
  spec.focal = 34.0f;
  spec.point_spacing = 0.5;
  return spec;
}

TEST(IlluminationSolver, SweepsConvergeToTheDirectSolutionOfTheJointSystem) {
  const Problem problem = make_problem(tiny_spec(), {0, 2, 3});
  ASSERT_FALSE(problem.ratios.empty());
  // Block Gauss–Seidel converges at a rate set by how strongly coherence couples the photos
  // against what anchors each one alone; with the paper's weights (grey 1e-3 against coherence
  // 10) that takes thousands of sweeps, so this tiny problem anchors the photos more firmly.
  IlluminationOptions options;
  options.grey_weight = 0.1;
  options.coherence_weight = 1.0;
  options.sweeps = 60;
  const IlluminationResult swept = solve_illumination(problem.collection, problem.points, problem.ratios, options);
  ASSERT_GT(swept.summary.coherence_points, 5u);
  const std::vector<ImageF> joint =
      solve_illumination_jointly(problem.collection, problem.points, problem.ratios, options);
  ASSERT_EQ(joint.size(), swept.illumination.size());
  for (std::size_t k = 0; k < joint.size(); ++k)
    EXPECT_LT(intrinsic::test::max_abs_difference(joint[k], swept.illumination[k]), 1e-4) << "photo " << k;
  // The joint solution is the minimum of the energy.
  const double minimum = illumination_energy(problem.collection, problem.points, problem.ratios, joint, options);
  EXPECT_LE(minimum, swept.summary.energy.back() * (1.0 + 1e-9));
}

TEST(IlluminationSolver, TheJointSolutionBoundsTheSweptEnergyWithThePapersWeights) {
  const Problem problem = make_problem(tiny_spec(), {0, 2, 3});
  const IlluminationOptions options;
  const std::vector<ImageF> joint =
      solve_illumination_jointly(problem.collection, problem.points, problem.ratios, options);
  const double minimum = illumination_energy(problem.collection, problem.points, problem.ratios, joint, options);
  // Four sweeps from the single-image initialisation approach it from above.
  const IlluminationResult swept = solve_illumination(problem.collection, problem.points, problem.ratios, options);
  EXPECT_LE(minimum, swept.summary.energy.back());
  EXPECT_LT(swept.summary.energy.back(), swept.summary.energy.front());
  // And it is a minimum: scaling one photo's illumination raises the energy.
  std::vector<ImageF> perturbed = joint;
  for (float& v : perturbed[1].values()) v *= 1.001f;
  EXPECT_GT(illumination_energy(problem.collection, problem.points, problem.ratios, perturbed, options), minimum);
}

TEST(IlluminationSolver, EnergyDecreasesWithEverySweep) {
  const Problem problem = make_problem(tiny_spec(), {0, 1, 2, 3});
  IlluminationOptions options;
  options.sweeps = 6;
  const IlluminationResult result = solve_illumination(problem.collection, problem.points, problem.ratios, options);
  ASSERT_EQ(result.summary.energy.size(), 7u);
  for (std::size_t s = 1; s < result.summary.energy.size(); ++s)
    EXPECT_LE(result.summary.energy[s], result.summary.energy[s - 1] * (1.0 + 1e-12)) << "sweep " << s;
  EXPECT_LT(result.summary.energy.back(), result.summary.energy.front());
  // The reported energies are the energy of the returned illumination.
  EXPECT_NEAR(illumination_energy(problem.collection, problem.points, problem.ratios, result.illumination, options),
              result.summary.energy.back(), 1e-9 * result.summary.energy.back());
}

TEST(IlluminationSolver, IterativeAndDirectSolversAgree) {
  const Problem problem = make_problem(tiny_spec(), {1, 3});
  // On this tiny problem the pair and coherence couplings are strong against the smoothness
  // prior, so the incomplete factor is far below A in some directions and the preconditioner
  // damps its smoothing steps; with the paper's grey weight and a heavier one.
  // Without and with the initialisation's correction on cells (cells of 8 pixels here).
  for (const double grey : {1e-3, 0.1})
    for (const int cell_spacing : {0, 8}) {
      IlluminationOptions direct, iterative;
      direct.grey_weight = iterative.grey_weight = grey;
      direct.linear_solver.kind = LinearSolverKind::kCholmod;
      iterative.linear_solver.kind = LinearSolverKind::kConjugateGradient;
      iterative.linear_solver.cg_tolerance = 1e-10;
      iterative.linear_solver.sweep_cg_tolerance = 1e-10;
      iterative.linear_solver.init_cg_tolerance = 1e-10;
      iterative.linear_solver.cell_spacing = cell_spacing;
      iterative.linear_solver.cell_min_pairs_per_pixel = 0.0;
      const IlluminationResult a = solve_illumination(problem.collection, problem.points, problem.ratios, direct);
      const IlluminationResult b = solve_illumination(problem.collection, problem.points, problem.ratios, iterative);
      EXPECT_TRUE(a.summary.direct);
      EXPECT_FALSE(b.summary.direct);
      EXPECT_GT(b.summary.cg_iterations, 0);
      for (std::size_t k = 0; k < a.illumination.size(); ++k)
        EXPECT_LT(intrinsic::test::max_abs_difference(a.illumination[k], b.illumination[k]), 1e-5)
            << "grey " << grey << ", cells of " << cell_spacing;
    }
}

TEST(IlluminationSolver, AnIterationLimitIsReportedAndItsLastIteratesKept) {
  const Problem problem = make_problem(tiny_spec(), {1, 3});
  IlluminationOptions options;
  options.linear_solver.kind = LinearSolverKind::kConjugateGradient;
  const IlluminationResult converged = solve_illumination(problem.collection, problem.points, problem.ratios, options);
  EXPECT_EQ(converged.summary.termination.type, TerminationType::kConvergence) << converged.summary.termination.message;
  EXPECT_EQ(converged.summary.termination.message, "");

  options.linear_solver.cg_max_iterations = 2;
  options.linear_solver.init_cg_tolerance = 1e-12;
  options.linear_solver.sweep_cg_tolerance = 1e-12;
  const IlluminationResult stopped = solve_illumination(problem.collection, problem.points, problem.ratios, options);
  const Termination& end = stopped.summary.termination;
  EXPECT_EQ(end.type, TerminationType::kNoConvergence);
  EXPECT_TRUE(end.usable());
  // Each photo and stage that stopped short is named, with the limit and the residual.
  const std::string& first = problem.collection.photos[problem.collection.decomposed[0]].name;
  EXPECT_NE(end.message.find(first + ", initialisation: conjugate gradients reached the iteration limit (2)"), std::string::npos)
      << end.message;
  EXPECT_NE(end.message.find(", sweep 4: "), std::string::npos) << end.message;
  EXPECT_NE(stopped.summary.brief().find("no convergence: "), std::string::npos);
  // The last iterates are an illumination: finite, the sweeps still lowering the energy of the
  // stopped initialisation, to near the converged one.
  for (const ImageF& image : stopped.illumination)
    for (const float v : image.values()) ASSERT_TRUE(std::isfinite(v));
  EXPECT_LT(stopped.summary.energy.back(), stopped.summary.energy.front());
  EXPECT_LT(stopped.summary.energy.back(), 2.0 * converged.summary.energy.back());
}

TEST(IlluminationSolver, AFactorPastTheMemoryBoundIsAnErrorNamingThePhoto) {
  const Problem problem = make_problem(tiny_spec(), {1, 3});
  IlluminationOptions options;
  options.linear_solver.kind = LinearSolverKind::kCholmod;
  const IlluminationResult unbounded = solve_illumination(problem.collection, problem.points, problem.ratios, options);
  options.linear_solver.max_factor_bytes = 1'000'000'000;
  const IlluminationResult bounded = solve_illumination(problem.collection, problem.points, problem.ratios, options);
  for (std::size_t k = 0; k < bounded.illumination.size(); ++k)
    EXPECT_EQ(intrinsic::test::max_abs_difference(bounded.illumination[k], unbounded.illumination[k]), 0.0);

  // 1200 pixels: a factor of some ten thousand values, past a bound of 10 kB.
  options.linear_solver.max_factor_bytes = 10'000;
  try {
    solve_illumination(problem.collection, problem.points, problem.ratios, options);
    FAIL() << "no error";
  } catch (const Error& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find(", channel "), std::string::npos) << what;
    EXPECT_NE(what.find("passes the bound of 0.01 MB"), std::string::npos) << what;
    bool names_a_photo = false;
    for (const int k : problem.collection.decomposed)
      names_a_photo = names_a_photo || what.starts_with(problem.collection.photos[k].name + ", channel ");
    EXPECT_TRUE(names_a_photo) << what;
  }
}

// The photos of a sweep's initialisation are solved at once on the threads there are: the result
// must not depend on how many. (Photos this small seldom order their coarse grids at the same
// moment; the orderings' shared random state is tested by CholeskyFactor's
// NestedDissectionGivesTheSameBitsOnTwoThreadsAtOnce.)
TEST(IlluminationSolver, SameBitsForAnyThreadCount) {
  const Problem problem = make_problem(tiny_spec(), {0, 1, 3, 4});
  IlluminationOptions options;
  options.linear_solver.kind = LinearSolverKind::kConjugateGradient;
  auto run = [&](int threads) {
    const ScopedThreadCount scoped(threads);
    return solve_illumination(problem.collection, problem.points, problem.ratios, options);
  };
  const IlluminationResult one = run(1);
  for (const int threads : {2, 3, 2}) {
    const IlluminationResult other = run(threads);
    ASSERT_EQ(other.illumination.size(), one.illumination.size());
    EXPECT_EQ(other.summary.cg_iterations, one.summary.cg_iterations) << threads << " threads";
    for (std::size_t k = 0; k < one.illumination.size(); ++k)
      EXPECT_TRUE(intrinsic::test::bit_identical(other.illumination[k], one.illumination[k]))
          << "photo " << k << ", " << threads << " threads";
  }
}

// Mean over points seen by >= 2 decomposed photos of the per-channel standard deviation of log
// reflectance across those photos.
double reflectance_spread(const Problem& problem, const std::vector<ImageF>& illumination) {
  const std::vector<int> slot = decomposed_slots(problem.collection);
  double total = 0.0;
  int count = 0;
  for (const int point : problem.points) {
    std::vector<Eigen::Vector3d> logs;
    for (const PointObservation& o : problem.collection.observations[point]) {
      if (slot[o.photo] < 0) continue;
      const Eigen::Vector3f radiance = problem.collection.photos[o.photo].radiance_at(o.pixel);
      Eigen::Vector3d l;
      for (int c = 0; c < 3; ++c)
        l[c] = std::log(radiance[c] / std::max(illumination[slot[o.photo]].data()[3 * o.pixel + c], 1e-4f));
      logs.push_back(l);
    }
    if (logs.size() < 2) continue;
    Eigen::Vector3d mean = Eigen::Vector3d::Zero(), square = Eigen::Vector3d::Zero();
    for (const auto& l : logs) {
      mean += l;
      square += l.cwiseProduct(l);
    }
    mean /= static_cast<double>(logs.size());
    square /= static_cast<double>(logs.size());
    total += (square - mean.cwiseProduct(mean)).cwiseMax(0.0).cwiseSqrt().mean();
    ++count;
  }
  return total / count;
}

TEST(IlluminationSolver, CoherenceLowersTheSpreadOfAPointsReflectanceAcrossViews) {
  CollectionSpec spec;
  spec.width = 56;
  spec.height = 42;
  spec.focal = 47.0f;
  const Problem problem = make_problem(spec, {0, 1, 2, 3, 4});
  IlluminationOptions without;
  without.coherence_weight = 0.0;
  const IlluminationOptions with;  // the paper's weight 10
  const double spread_without =
      reflectance_spread(problem, solve_illumination(problem.collection, problem.points, problem.ratios, without).illumination);
  const double spread_with =
      reflectance_spread(problem, solve_illumination(problem.collection, problem.points, problem.ratios, with).illumination);
  EXPECT_LT(spread_with, 0.5 * spread_without) << spread_with << " vs " << spread_without;
}

// Mean over the decomposed photos of the scale-invariant error of log reflectance against the
// truth: per photo and channel, the mean squared log difference after its mean is removed.
double reflectance_error(const test::RenderedCollection& rendered, const PhotoCollection& collection,
                         const std::vector<ImageF>& illumination) {
  double total = 0.0;
  for (std::size_t k = 0; k < collection.decomposed.size(); ++k) {
    const int photo = collection.decomposed[k];
    const ImageF reflectance = reflectance_from_illumination(collection.photos[photo].radiance, illumination[k]);
    const ImageF& truth = rendered.true_albedo[photo];
    for (int c = 0; c < 3; ++c) {
      double sum = 0.0, square = 0.0;
      int count = 0;
      for (std::size_t i = 0; i < truth.pixel_count(); ++i) {
        const double t = truth.data()[3 * i + c], r = reflectance.data()[3 * i + c];
        if (t <= 0.0 || r <= 0.0) continue;
        const double d = std::log(r / t);
        sum += d;
        square += d * d;
        ++count;
      }
      total += square / count - (sum / count) * (sum / count);
    }
  }
  return total / (3.0 * static_cast<double>(collection.decomposed.size()));
}

double solved_reflectance_error(const test::RenderedCollection& rendered, const Problem& problem,
                                const IlluminationOptions& options) {
  return reflectance_error(rendered, problem.collection,
                           solve_illumination(problem.collection, problem.points, problem.ratios, options).illumination);
}

// Points every 1.5 m on a ground of 1 m patches: most pixels are constrained by no pair.
CollectionSpec sparse_spec() {
  CollectionSpec spec;
  spec.width = 64;
  spec.height = 48;
  spec.focal = 54.0f;
  spec.point_spacing = 1.5;
  return spec;
}

// Photos 0, 2 and 5 of a rendered collection decomposed, with the points, pairs and ratios that
// the pipeline finds in it.
Problem pipeline_problem(const test::RenderedCollection& rendered) {
  Problem problem{rendered.collection({0, 2, 5}), {}, {}};
  problem.points = resample_points(problem.collection).selected;
  const auto normals = estimate_normals(problem.collection);
  const auto pairs = sample_candidate_pairs(problem.collection.points, normals, problem.points);
  problem.ratios = estimate_reflectance_ratios(problem.collection, pairs.pairs).reliable;
  return problem;
}

TEST(IlluminationSolver, TheSingleImageGreyTargetKeepsTheAlbedoOfUnconstrainedPixels) {
  // On the sparse points, with the paper's luminance target the unconstrained pixels'
  // illumination is the luminance, so the patches' brightness lands in the illumination; the
  // single-image target keeps it in the reflectance.
  const test::RenderedCollection rendered = render_collection(sparse_spec());
  const Problem problem = pipeline_problem(rendered);
  ASSERT_FALSE(problem.ratios.empty());
  IlluminationOptions luminance, single_image;
  luminance.grey_target = GreyTarget::kLuminance;
  single_image.grey_target = GreyTarget::kSingleImage;
  const double error_luminance = solved_reflectance_error(rendered, problem, luminance);
  const double error_single_image = solved_reflectance_error(rendered, problem, single_image);
  EXPECT_LT(error_single_image, 0.5 * error_luminance) << error_single_image << " vs " << error_luminance;
}

TEST(IlluminationSolver, AShadingPriorDecidesTheUnconstrainedPixels) {
  // On the sparse points, with each photo's true illumination as its prior the albedo is close
  // to the truth; with the truth times a horizontal ramp of e^0.6 across the image, the pixels
  // no pair reaches take the ramp into their albedo. The ramp's log has a variance of
  // 0.6^2 / 12 = 0.03 over the image, the error measure's units.
  test::RenderedCollection rendered = render_collection(sparse_spec());
  auto solve_with_priors = [&](float ramp) {
    for (std::size_t k = 0; k < rendered.photos.size(); ++k) {
      ImageF prior = rendered.true_illumination[k];
      for (int y = 0; y < prior.height(); ++y)
        for (int x = 0; x < prior.width(); ++x)
          for (int c = 0; c < prior.channels(); ++c)
            prior(x, y, c) *= std::exp(ramp * static_cast<float>(x) / static_cast<float>(prior.width()));
      rendered.photos[k].shading_prior = prior;
    }
    const Problem problem = pipeline_problem(rendered);
    EXPECT_FALSE(problem.ratios.empty());
    IlluminationOptions options;
    options.grey_target = GreyTarget::kShadingPrior;
    return solved_reflectance_error(rendered, problem, options);
  };
  const double error_truth = solve_with_priors(0.0f);
  const double error_ramp = solve_with_priors(0.6f);
  EXPECT_LT(error_truth, 2e-3);
  EXPECT_GT(error_ramp, 0.5 * 0.03) << error_ramp << " vs " << error_truth;
}

TEST(IlluminationSolver, AMissingOrMisshapenShadingPriorIsAnError) {
  const CollectionSpec spec = tiny_spec();
  test::RenderedCollection rendered = render_collection(spec);
  Problem problem = make_problem(spec, {0, 2});
  IlluminationOptions prior;
  prior.grey_target = GreyTarget::kShadingPrior;
  EXPECT_THROW(solve_illumination(problem.collection, problem.points, problem.ratios, prior), InvalidArgument);
  rendered.photos[0].shading_prior = ImageF(spec.width - 1, spec.height, 1, 1.0f);
  EXPECT_THROW(rendered.collection({0, 2}), InvalidArgument);
}

TEST(IlluminationSolver, PairsWhosePhotosDisagreePullLess) {
  // Every third reliable pair gets a wrong ratio (off by a factor e^0.7) and the inlier fraction
  // of a pair that only just passed the reliability test (half its photos near the median). The
  // uniform weights of the paper let those ratios into the illumination; weighting each pair by
  // its inlier fraction to the 4th power keeps most of their error out of the albedo.
  const CollectionSpec spec = tiny_spec();
  const test::RenderedCollection rendered = render_collection(spec);
  Problem problem = make_problem(spec, {0, 2, 4});
  ASSERT_GT(problem.ratios.size(), 30u);
  for (std::size_t k = 0; k < problem.ratios.size(); k += 3) {
    problem.ratios[k].log_ratio.array() += 0.7f;
    problem.ratios[k].inlier_fraction = 0.5f;
  }
  IlluminationOptions uniform, weighted;
  uniform.pair_inlier_exponent = 0.0;
  weighted.pair_inlier_exponent = 4.0;
  const double error_uniform = solved_reflectance_error(rendered, problem, uniform);
  const double error_weighted = solved_reflectance_error(rendered, problem, weighted);
  EXPECT_LT(error_weighted, 0.5 * error_uniform) << error_weighted << " vs " << error_uniform;
}

TEST(IlluminationSolver, RejectsInvalidOptions) {
  IlluminationOptions options;
  options.grey_weight = 0.0;
  EXPECT_THROW(options.validate(), InvalidArgument);
  options = {};
  options.sweeps = -1;
  EXPECT_THROW(options.validate(), InvalidArgument);
  options = {};
  options.pair_inlier_exponent = -1.0;
  EXPECT_THROW(options.validate(), InvalidArgument);
  for (const double tolerance : {0.0, 1.0}) {
    options = {};
    options.linear_solver.init_cg_tolerance = tolerance;
    EXPECT_THROW(options.validate(), InvalidArgument) << tolerance;
  }
  for (const int spacing : {-1, 1}) {
    options = {};
    options.linear_solver.cell_spacing = spacing;
    EXPECT_THROW(options.validate(), InvalidArgument) << spacing;
  }
  options = {};
  options.linear_solver.cell_min_pairs_per_pixel = -0.1;
  EXPECT_THROW(options.validate(), InvalidArgument);
}

TEST(IlluminationSolver, ReflectanceIsRadianceOverIllumination) {
  ImageF radiance(2, 1, 3, 0.5f), illumination(2, 1, 3, 0.25f);
  illumination(1, 0, 1) = -1.0f;
  const ImageF reflectance = reflectance_from_illumination(radiance, illumination);
  EXPECT_FLOAT_EQ(reflectance(0, 0, 0), 2.0f);
  EXPECT_FLOAT_EQ(reflectance(1, 0, 1), 0.5f / 1e-4f);
}

TEST(GreyTarget, ParsesTheToolsNames) {
  EXPECT_EQ(parse_grey_target("luminance"), GreyTarget::kLuminance);
  EXPECT_EQ(parse_grey_target("single-image"), GreyTarget::kSingleImage);
  EXPECT_EQ(parse_grey_target("shading-prior"), GreyTarget::kShadingPrior);
  EXPECT_THROW(parse_grey_target("truth"), InvalidArgument);
}

}  // namespace
}  // namespace intrinsic::collection
