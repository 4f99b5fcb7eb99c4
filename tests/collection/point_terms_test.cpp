// The eq. 8 pair terms and eq. 16 coherence terms applied without their matrix (lib/collection
// internals): the product against the dense matrix written from the terms' definitions, and
// the preconditioner's part of it (the blocks within each footprint) against the same blocks.
#include <gtest/gtest.h>

#include <random>
#include <vector>

#include <Eigen/Dense>

#include "image_system.hpp"
#include "intrinsic/core/parallel.hpp"

namespace intrinsic::collection::detail {
namespace {

constexpr int kWidth = 9, kHeight = 7;

// The pixels within `radius` of (x, y), clipped at the border, as the solver lists them.
Footprint rectangle(int x0, int y0, int radius, int width = kWidth, int height = kHeight) {
  Footprint f;
  for (int y = std::max(0, y0 - radius); y <= std::min(height - 1, y0 + radius); ++y)
    for (int x = std::max(0, x0 - radius); x <= std::min(width - 1, x0 + radius); ++x) f.pixels.push_back(x + y * width);
  f.weight = 1.0 / static_cast<double>(f.pixels.size());
  return f;
}

struct Terms {
  std::vector<Footprint> footprints;
  std::vector<PairTerm> pairs;
  std::vector<PointTerms::Coherence> coherence;
};

// Footprints in the middle, at edges and corners, overlapping ones, and one 5x5 (radius 2).
Terms make_terms() {
  Terms t;
  t.footprints = {rectangle(4, 3, 1), rectangle(0, 0, 1), rectangle(8, 6, 1), rectangle(5, 3, 1),
                  rectangle(2, 6, 1), rectangle(4, 3, 2), rectangle(7, 1, 0)};
  std::mt19937 random(7);
  std::uniform_real_distribution<double> ratio(0.3, 3.0), weight(0.2, 1.0);
  const int ends[][2] = {{0, 1}, {2, 0}, {3, 0}, {1, 4}, {5, 2}, {6, 3}, {4, 6}, {0, 2}};
  for (const auto& e : ends) t.pairs.push_back({e[0], e[1], {ratio(random), ratio(random), ratio(random)}, weight(random)});
  // Coherence on footprints with and without pairs, one of them twice.
  for (const int point : {0, 3, 5, 3})
    t.coherence.push_back({point, Eigen::Vector3d(weight(random), weight(random), weight(random))});
  t.footprints.push_back(rectangle(1, 4, 1));  // seen by coherence only
  t.coherence.push_back({7, Eigen::Vector3d(weight(random), weight(random), weight(random))});
  return t;
}

Eigen::VectorXd indicator(const Footprint& f) {
  Eigen::VectorXd v = Eigen::VectorXd::Zero(kWidth * kHeight);
  for (const int pixel : f.pixels) v[pixel] = f.weight;
  return v;
}

// Σ_pairs w_pair w (Q^½ f_q − Q^-½ f_p)(…)ᵀ of channel c, f the footprint's averaging row, and
// with_coherence Σ_coherence weight_c f fᵀ.
Eigen::MatrixXd dense_matrix(const Terms& t, int channel, double w_pair, bool with_coherence) {
  Eigen::MatrixXd m = Eigen::MatrixXd::Zero(kWidth * kHeight, kWidth * kHeight);
  for (const PairTerm& pair : t.pairs) {
    const double q = pair.ratio[channel];
    const Eigen::VectorXd u = std::sqrt(q) * indicator(t.footprints[pair.q]) - indicator(t.footprints[pair.p]) / std::sqrt(q);
    m += w_pair * pair.weight * u * u.transpose();
  }
  if (with_coherence)
    for (const PointTerms::Coherence& c : t.coherence) {
      const Eigen::VectorXd u = indicator(t.footprints[c.point]);
      m += c.weight[channel] * u * u.transpose();
    }
  return m;
}

TEST(PointTerms, AddTheTermsMatrixTimesEachChannel) {
  const Terms t = make_terms();
  constexpr double kPairWeight = 1.7;
  const PointTerms op(t.pairs, t.coherence, t.footprints, kPairWeight);
  const int n = kWidth * kHeight;
  std::mt19937 random(3);
  std::uniform_real_distribution<double> value(-1.0, 1.0);
  for (const bool with_coherence : {false, true}) {
    std::vector<double> x(3 * n), y(3 * n);
    for (double& v : x) v = value(random);
    for (double& v : y) v = value(random);
    const std::vector<double> before = y;
    op.multiply_add(with_coherence, x.data(), y.data());
    for (int c = 0; c < 3; ++c) {
      Eigen::VectorXd xc(n);
      for (int i = 0; i < n; ++i) xc[i] = x[3 * i + c];
      const Eigen::VectorXd expected = dense_matrix(t, c, kPairWeight, with_coherence) * xc;
      for (int i = 0; i < n; ++i)
        EXPECT_NEAR(y[3 * i + c] - before[3 * i + c], expected[i], 1e-12)
            << "pixel " << i << " channel " << c << (with_coherence ? " with coherence" : "");
    }
  }
}

// Enough footprints for the parallel passes (bands of footprints spread by parity): against
// the terms summed one by one from their definitions, and the same bits on 1 and 2 threads.
TEST(PointTerms, AddTheTermsMatrixTimesEachChannelInParallel) {
  constexpr int kBigWidth = 160, kBigHeight = 120, kFootprints = 6000;
  std::mt19937 random(13);
  std::uniform_int_distribution<int> x_of(0, kBigWidth - 1), y_of(0, kBigHeight - 1), point(0, kFootprints - 1);
  std::uniform_real_distribution<double> ratio(0.3, 3.0), weight(0.2, 1.0), value(-1.0, 1.0);
  Terms t;
  for (int k = 0; k < kFootprints; ++k)
    t.footprints.push_back(rectangle(x_of(random), y_of(random), k % 7 == 0 ? 2 : 1, kBigWidth, kBigHeight));
  for (int k = 0; k < 2 * kFootprints; ++k)
    t.pairs.push_back({point(random), point(random), {ratio(random), ratio(random), ratio(random)}, weight(random)});
  for (int k = 0; k < kFootprints / 3; ++k)
    t.coherence.push_back({point(random), Eigen::Vector3d(weight(random), weight(random), weight(random))});
  constexpr double kPairWeight = 0.8;
  const PointTerms op(t.pairs, t.coherence, t.footprints, kPairWeight);
  const int n = kBigWidth * kBigHeight;
  std::vector<double> x(3 * n);
  for (double& v : x) v = value(random);
  const auto mean = [&](const Footprint& f, int c) {
    double sum = 0.0;
    for (const int pixel : f.pixels) sum += x[3 * pixel + c];
    return f.weight * sum;
  };
  const auto spread = [&](const Footprint& f, int c, double g, std::vector<double>& y) {
    for (const int pixel : f.pixels) y[3 * pixel + c] += f.weight * g;
  };
  for (const bool with_coherence : {false, true}) {
    std::vector<double> expected(3 * n, 0.0);
    for (int c = 0; c < 3; ++c) {
      for (const PairTerm& pair : t.pairs) {
        const double root_q = std::sqrt(pair.ratio[c]);
        const double residual = root_q * mean(t.footprints[pair.q], c) - mean(t.footprints[pair.p], c) / root_q;
        const double g = kPairWeight * pair.weight * residual;
        spread(t.footprints[pair.q], c, root_q * g, expected);
        spread(t.footprints[pair.p], c, -g / root_q, expected);
      }
      if (with_coherence)
        for (const PointTerms::Coherence& term : t.coherence)
          spread(t.footprints[term.point], c, term.weight[c] * mean(t.footprints[term.point], c), expected);
    }
    std::vector<double> one(3 * n, 0.0), two(3 * n, 0.0);
    {
      const ScopedThreadCount threads(1);
      op.multiply_add(with_coherence, x.data(), one.data());
    }
    {
      const ScopedThreadCount threads(2);
      op.multiply_add(with_coherence, x.data(), two.data());
    }
    double largest = 0.0, error = 0.0;
    for (int i = 0; i < 3 * n; ++i) {
      largest = std::max(largest, std::abs(expected[i]));
      error = std::max(error, std::abs(one[i] - expected[i]));
    }
    EXPECT_LT(error, 1e-12 * largest) << (with_coherence ? "with coherence" : "");
    EXPECT_EQ(one, two) << (with_coherence ? "with coherence" : "");
  }
}

// The pair terms' Galerkin matrix on cells against Πᵀ P_c Π with Π written out (cells of 4
// pixels: footprints across two and four cells).
TEST(PointTerms, AddThePairTermsOnCells) {
  const Terms t = make_terms();
  constexpr double kPairWeight = 1.3;
  constexpr int kSpacing = 4;
  const PointTerms op(t.pairs, t.coherence, t.footprints, kPairWeight);
  ImageF guide(kWidth, kHeight, 3);
  std::mt19937 random(5);
  std::uniform_real_distribution<float> colour(0.1f, 0.9f);
  for (float& v : guide.values()) v = colour(random);
  const CellCorrection cells(guide, kSpacing);
  Eigen::MatrixXd p = Eigen::MatrixXd::Zero(kWidth * kHeight, cells.unknowns());
  for (int y = 0; y < kHeight; ++y)
    for (int x = 0; x < kWidth; ++x) {
      const int column = 4 * (x / kSpacing + (y / kSpacing) * ((kWidth + kSpacing - 1) / kSpacing));
      p(x + y * kWidth, column) = 1.0;
      for (int c = 0; c < 3; ++c) p(x + y * kWidth, column + 1 + c) = guide(x, y, c);
    }
  std::array<Eigen::MatrixXd, 3> galerkin;
  for (auto& g : galerkin) g = Eigen::MatrixXd::Identity(cells.unknowns(), cells.unknowns());
  op.add_cell_galerkin(cells, galerkin);
  for (int c = 0; c < 3; ++c) {
    const Eigen::MatrixXd expected = Eigen::MatrixXd::Identity(cells.unknowns(), cells.unknowns()) +
                                     p.transpose() * dense_matrix(t, c, kPairWeight, false) * p;
    EXPECT_LT((galerkin[c] - expected).cwiseAbs().maxCoeff(), 1e-12 * expected.cwiseAbs().maxCoeff()) << "channel " << c;
  }
}

TEST(PointTerms, GiveThePreconditionerTheBlocksWithinEachFootprint) {
  const Terms t = make_terms();
  constexpr double kPairWeight = 0.6;
  const PointTerms op(t.pairs, t.coherence, t.footprints, kPairWeight);
  GridStencil<double> stencil(kWidth, kHeight);
  op.add_footprint_blocks(stencil);
  const Eigen::SparseMatrix<double> lower = stencil.to_sparse_lower();
  const Eigen::MatrixXd got = Eigen::MatrixXd(lower).selfadjointView<Eigen::Lower>();

  // The channel mean of each term's own blocks: (w_pair w Q) f_q f_qᵀ and (w_pair w / Q) f_p f_pᵀ,
  // and weight f fᵀ of the coherence terms; a footprint wider than 3x3 (beyond the stencil's
  // reach) gives its diagonal only.
  Eigen::MatrixXd expected = Eigen::MatrixXd::Zero(kWidth * kHeight, kWidth * kHeight);
  const auto add_block = [&](const Footprint& f, double scale) {
    const Eigen::VectorXd u = indicator(f);
    Eigen::MatrixXd block = scale * u * u.transpose();
    if (f.pixels.size() > 9) block = Eigen::MatrixXd(block.diagonal().asDiagonal());
    expected += block;
  };
  for (const PairTerm& pair : t.pairs) {
    double q_scale = 0.0, p_scale = 0.0;
    for (int c = 0; c < 3; ++c) {
      q_scale += kPairWeight * pair.weight * pair.ratio[c] / 3.0;
      p_scale += kPairWeight * pair.weight / pair.ratio[c] / 3.0;
    }
    add_block(t.footprints[pair.q], q_scale);
    add_block(t.footprints[pair.p], p_scale);
  }
  for (const PointTerms::Coherence& c : t.coherence) add_block(t.footprints[c.point], c.weight.mean());
  EXPECT_LT((got - expected).cwiseAbs().maxCoeff(), 1e-14);
  // It is the matrix without the couplings between a pair's two footprints: on pixels that
  // only 3x3 footprints cover, away from the other end of their pairs, the diagonals agree.
  const Eigen::MatrixXd mean = (dense_matrix(t, 0, kPairWeight, true) + dense_matrix(t, 1, kPairWeight, true) +
                                dense_matrix(t, 2, kPairWeight, true)) / 3.0;
  EXPECT_NEAR(got(0, 0), mean(0, 0), 1e-14);  // the corner footprint 1 alone covers pixel 0
}

}  // namespace
}  // namespace intrinsic::collection::detail
