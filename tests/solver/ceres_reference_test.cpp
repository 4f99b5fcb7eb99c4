// The solver against an independent reference: the same (smoothed) energy, built term by term
// as Ceres residuals with automatic derivatives and minimised by Levenberg-Marquardt, with the
// stroke and chroma-bin auxiliaries as free parameters (their optimum is the closed-form mean
// the solver uses, so both minimise the same function of r and s).
#include <gtest/gtest.h>

#include <ceres/ceres.h>

#include <cmath>
#include <random>

#include "intrinsic/solver/intrinsic_solver.hpp"

namespace intrinsic::solver {
namespace {

struct FitResidual {
  double weight, i0, i1, i2;
  template <typename T>
  bool operator()(const T* x, T* residual) const {
    const double i[3] = {i0, i1, i2};
    for (int c = 0; c < 3; ++c) residual[c] = weight * (T(i[c]) - x[c] - x[3]);
    return true;
  }
};

// r_a - r_b, whose squared norm t enters eq. 6 through SparsityLoss.
struct ReflectanceDifference {
  template <typename T>
  bool operator()(const T* a, const T* b, T* residual) const {
    for (int c = 0; c < 3; ++c) residual[c] = a[c] - b[c];
    return true;
  }
};

// rho(t) = w ((t + delta^2)^(p/2) - delta^p): eq. 6's smoothed p-norm as a Ceres loss, so that
// Ceres handles the non-quadratic part with its own second-order correction.
class SparsityLoss : public ceres::LossFunction {
 public:
  SparsityLoss(double weight, double p, double delta) : w_(weight), p_(p), d2_(delta * delta) {}
  void Evaluate(double t, double rho[3]) const override {
    const double h = 0.5 * p_;
    rho[0] = w_ * (std::pow(t + d2_, h) - std::pow(d2_, h));
    rho[1] = w_ * h * std::pow(t + d2_, h - 1.0);
    rho[2] = w_ * h * (h - 1.0) * std::pow(t + d2_, h - 2.0);
  }

 private:
  double w_, p_, d2_;
};

struct ShadingResidual {
  double weight;
  template <typename T>
  bool operator()(const T* a, const T* b, T* residual) const {
    residual[0] = weight * (a[3] - b[3]);
    return true;
  }
};

struct ChromaResidual {
  double weight, i0, i1, i2;
  template <typename T>
  bool operator()(const T* x, T* residual) const {
    const T d[3] = {x[0] - i0, x[1] - i1, x[2] - i2};
    const T mean = (d[0] + d[1] + d[2]) / 3.0;
    for (int c = 0; c < 3; ++c) residual[c] = weight * (d[c] - mean);
    return true;
  }
};

// Reflectance (channels 0-2) or shading (channel 3) of a pixel against a 3- or 1-vector target.
struct TargetResidual {
  double weight;
  bool shading;
  template <typename T>
  bool operator()(const T* x, const T* target, T* residual) const {
    if (shading) {
      residual[0] = weight * (x[3] - target[0]);
      residual[1] = residual[2] = T(0.0);
    } else {
      for (int c = 0; c < 3; ++c) residual[c] = weight * (x[c] - target[c]);
    }
    return true;
  }
};

// Solves the energy with Ceres from the solver's own initialisation (r = i, s = 0) and
// returns the minimiser.
LogLayers solve_with_ceres(const IntrinsicEnergy& energy) {
  const IntrinsicOptions& o = energy.options();
  const int w = energy.width(), h = energy.height();
  const std::size_t n = energy.size();
  std::vector<double> x(4 * n);
  for (std::size_t k = 0; k < n; ++k) {
    for (int c = 0; c < 3; ++c) x[4 * k + c] = energy.log_image()[c][k];
    x[4 * k + 3] = 0.0;
  }
  std::vector<double> bins(3 * energy.bin_count(), 0.0);
  std::vector<double> strokes(3 * energy.strokes().size(), 0.0);
  for (std::size_t i = 0; i < energy.strokes().size(); ++i)
    for (int c = 0; c < 3; ++c) strokes[3 * i + c] = energy.strokes()[i].log_color[c];

  ceres::Problem problem;
  const auto& li = energy.log_image();
  for (std::size_t k = 0; k < n; ++k) {
    double* xk = &x[4 * k];
    problem.AddParameterBlock(xk, 4);
    const double m = energy.fit_weight()[k];
    if (m <= 0.0) continue;
    problem.AddResidualBlock(new ceres::AutoDiffCostFunction<FitResidual, 3, 4>(
                                 new FitResidual{std::sqrt(m), li[0][k], li[1][k], li[2][k]}),
                             nullptr, xk);
    problem.AddResidualBlock(new ceres::AutoDiffCostFunction<ChromaResidual, 3, 4>(new ChromaResidual{
                                 std::sqrt(o.w_reg * o.w_chroma * m), li[0][k], li[1][k], li[2][k]}),
                             nullptr, xk);
    if (energy.chroma_bin()[k] >= 0 && o.w_global > 0.0f)
      problem.AddResidualBlock(new ceres::AutoDiffCostFunction<TargetResidual, 3, 4, 3>(
                                   new TargetResidual{std::sqrt(o.w_reg * o.w_global * m), false}),
                               nullptr, xk, &bins[3 * energy.chroma_bin()[k]]);
    if (const int id = energy.stroke_id()[k]; id > 0) {
      const StrokeTerm& term = energy.strokes()[id - 1];
      double* target = &strokes[3 * (id - 1)];
      problem.AddResidualBlock(new ceres::AutoDiffCostFunction<TargetResidual, 3, 4, 3>(new TargetResidual{
                                   std::sqrt(o.w_user * energy.stroke_weight()[k]),
                                   term.type == io::StrokeType::kConstantShading}),
                               nullptr, xk, target);
    }
  }
  auto add_edge = [&](std::size_t a, std::size_t b, double chroma_w, double shading_w) {
    if (chroma_w > 0.0)
      problem.AddResidualBlock(new ceres::AutoDiffCostFunction<ReflectanceDifference, 3, 4, 4>(new ReflectanceDifference),
                               new SparsityLoss(o.w_reg * o.w_sparsity * chroma_w, o.p, o.delta), &x[4 * a], &x[4 * b]);
    if (shading_w > 0.0)
      problem.AddResidualBlock(new ceres::AutoDiffCostFunction<ShadingResidual, 1, 4, 4>(
                                   new ShadingResidual{std::sqrt(o.w_reg * o.w_shading * shading_w)}),
                               nullptr, &x[4 * a], &x[4 * b]);
  };
  for (int y = 0; y < h; ++y)
    for (int xx = 0; xx < w; ++xx) {
      const std::size_t k = static_cast<std::size_t>(y) * w + xx;
      if (xx + 1 < w) add_edge(k, k + 1, energy.chroma_weight_right()[k], energy.shading_weight_right()[k]);
      if (y + 1 < h) add_edge(k, k + w, energy.chroma_weight_down()[k], energy.shading_weight_down()[k]);
    }
  for (std::size_t i = 0; i < energy.strokes().size(); ++i)
    if (energy.strokes()[i].type == io::StrokeType::kRecolor && problem.HasParameterBlock(&strokes[3 * i]))
      problem.SetParameterBlockConstant(&strokes[3 * i]);

  ceres::Solver::Options options;
  options.linear_solver_type = ceres::SPARSE_NORMAL_CHOLESKY;
  options.max_num_iterations = 500;
  options.function_tolerance = 1e-12;
  options.gradient_tolerance = 1e-12;
  options.parameter_tolerance = 1e-12;
  options.num_threads = 2;
  ceres::Solver::Summary summary;
  ceres::Solve(options, &problem, &summary);
  EXPECT_TRUE(summary.IsSolutionUsable()) << summary.BriefReport();

  LogLayers out(w, h);
  for (std::size_t k = 0; k < n; ++k) {
    for (int c = 0; c < 3; ++c) out.r[c][k] = static_cast<float>(x[4 * k + c]);
    out.s[k] = static_cast<float>(x[4 * k + 3]);
  }
  return out;
}

// Piecewise-constant albedo (four patches, two sharing a chromaticity) under smooth shading
// with a little noise.
IntrinsicProblem test_scene(int w, int h) {
  std::mt19937 rng(7);
  std::normal_distribution<float> noise(0.0f, 0.01f);
  const float albedo[4][3] = {{0.7f, 0.2f, 0.1f}, {0.2f, 0.5f, 0.7f}, {0.35f, 0.1f, 0.05f}, {0.6f, 0.6f, 0.6f}};
  IntrinsicProblem problem;
  problem.image = ImageF(w, h, 3);
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) {
      const int patch = (x * 2 / w) + 2 * (y * 2 / h);
      const float shading = 0.3f + 0.6f * std::exp(-((x - 0.7f * w) * (x - 0.7f * w) + (y - 0.3f * h) * (y - 0.3f * h)) / (0.5f * w * w));
      for (int c = 0; c < 3; ++c) problem.image(x, y, c) = std::max(0.0f, albedo[patch][c] * shading * (1.0f + noise(rng)));
    }
  return problem;
}

void add_square_stroke(IntrinsicProblem& problem, io::StrokeType type, int x0, int y0, int side,
                       Eigen::Vector3f color = Eigen::Vector3f::Zero()) {
  if (problem.strokes.empty()) problem.strokes = strokes::StrokeMap(problem.width(), problem.height());
  problem.strokes.constraints.push_back({type, color});
  const auto id = static_cast<std::uint8_t>(problem.strokes.constraints.size());
  for (int y = y0; y < y0 + side; ++y)
    for (int x = x0; x < x0 + side; ++x) {
      const float d = std::max(std::abs(x - (x0 + side / 2.0f)), std::abs(y - (y0 + side / 2.0f))) / (side / 2.0f);
      problem.strokes.id(x, y) = id;
      problem.strokes.weight(x, y) = 1.0f - d * d;
    }
}

void expect_within_one_percent_of_ceres(const IntrinsicProblem& problem, const IntrinsicOptions& options) {
  const IntrinsicEnergy energy(problem, options);
  const double reference = energy.evaluate(solve_with_ceres(energy)).total;
  const IntrinsicResult result = decompose(problem, options);
  const double ours = result.summary.final_energy.total;
  testing::Test::RecordProperty("ceres_energy", std::to_string(reference));
  testing::Test::RecordProperty("solver_energy", std::to_string(ours));
  std::printf("energy: solver %.6g, ceres %.6g (ratio %.4f); %s\n", ours, reference, ours / reference,
              result.summary.brief().c_str());
  EXPECT_LE(ours, 1.01 * reference);
}

TEST(CeresReference, WithoutStrokes) {
  expect_within_one_percent_of_ceres(test_scene(48, 48), IntrinsicOptions{});
}

TEST(CeresReference, WithShadingAndReflectanceStrokes) {
  IntrinsicProblem problem = test_scene(48, 48);
  add_square_stroke(problem, io::StrokeType::kConstantShading, 4, 4, 12);
  add_square_stroke(problem, io::StrokeType::kConstantReflectance, 30, 28, 12);
  expect_within_one_percent_of_ceres(problem, IntrinsicOptions{});
}

TEST(CeresReference, WithRecolourStroke) {
  IntrinsicProblem problem = test_scene(40, 32);
  add_square_stroke(problem, io::StrokeType::kRecolor, 4, 18, 10, Eigen::Vector3f(0.2f, 0.6f, 0.3f));
  expect_within_one_percent_of_ceres(problem, IntrinsicOptions{});
}

}  // namespace
}  // namespace intrinsic::solver
