#include "image_system.hpp"

#include <algorithm>
#include <cmath>

#include "intrinsic/collection/matting_laplacian.hpp"
#include "intrinsic/core/error.hpp"

namespace intrinsic::collection::detail {

namespace {
// Pixels between the coarse-grid nodes of the iterative solver's preconditioner.
constexpr int kCoarseSpacing = 16;
}  // namespace

Eigen::VectorXd channel_vector(const ImageF& image, int channel) {
  Eigen::VectorXd v(static_cast<Eigen::Index>(image.pixel_count()));
  for (std::size_t i = 0; i < image.pixel_count(); ++i) v[static_cast<Eigen::Index>(i)] = image.data()[i * image.channels() + channel];
  return v;
}

void set_channel(ImageF& image, int channel, const Eigen::VectorXd& values) {
  for (std::size_t i = 0; i < image.pixel_count(); ++i)
    image.data()[i * image.channels() + channel] = static_cast<float>(values[static_cast<Eigen::Index>(i)]);
}

CollectionTerms build_terms(const PhotoCollection& collection, std::span<const int> points,
                            std::span<const PairRatio> ratios, float min_radiance) {
  const std::vector<int> slot = decomposed_slots(collection);
  const auto usable = [&](const PointObservation& o) {
    return slot[o.photo] >= 0 && collection.photos[o.photo].radiance_at(o.pixel).minCoeff() >= min_radiance;
  };
  CollectionTerms terms;
  terms.pairs.resize(collection.decomposed.size());
  for (const PairRatio& ratio : ratios) {
    require(ratio.p >= 0 && ratio.q >= 0 && static_cast<std::size_t>(std::max(ratio.p, ratio.q)) < collection.points.size(),
            "solve_illumination: pair index out of range");
    const auto& a = collection.observations[ratio.p];
    const auto& b = collection.observations[ratio.q];
    for (std::size_t i = 0, j = 0; i < a.size() && j < b.size();) {
      if (a[i].photo < b[j].photo) { ++i; continue; }
      if (b[j].photo < a[i].photo) { ++j; continue; }
      if (usable(a[i]) && usable(b[j])) {
        const CollectionPhoto& photo = collection.photos[a[i].photo];
        // Eq. 7: Q_j(p,q) = I_j(p)/I_j(q) · R(q)/R(p).
        const Eigen::Vector3d ip = photo.radiance_at(a[i].pixel).cast<double>();
        const Eigen::Vector3d iq = photo.radiance_at(b[j].pixel).cast<double>();
        const Eigen::Vector3d reflectance_ratio = ratio.log_ratio.cast<double>().array().exp();
        terms.pairs[slot[a[i].photo]].push_back({a[i].pixel, b[j].pixel, (ip.array() / iq.array() * reflectance_ratio.array()).matrix()});
      }
      ++i;
      ++j;
    }
  }
  for (const int point : points) {
    require(point >= 0 && static_cast<std::size_t>(point) < collection.points.size(),
            "solve_illumination: point index out of range");
    CoherencePoint seen;
    for (const PointObservation& o : collection.observations[point])
      if (usable(o))
        seen.push_back({slot[o.photo], o.pixel, collection.photos[o.photo].radiance_at(o.pixel).cast<double>()});
    if (seen.size() < 2) continue;
    terms.coherence_terms += seen.size();
    terms.coherence.push_back(std::move(seen));
  }
  return terms;
}

SparseLower base_matrix(const ImageF& radiance, const IlluminationOptions& options) {
  SparseLower base = options.smoothness_weight * matting_laplacian(radiance, options.epsilon);
  // The diagonal is always in the pattern (every pixel lies in a window, or the image is too
  // small for windows and the pattern still holds the diagonal).
  for (Eigen::Index i = 0; i < base.rows(); ++i) base.coeffRef(i, i) += options.grayscale_weight;
  return base;
}

Eigen::VectorXd grey_target(const ImageF& radiance) {
  Eigen::VectorXd grey(static_cast<Eigen::Index>(radiance.pixel_count()));
  for (std::size_t i = 0; i < radiance.pixel_count(); ++i) {
    const float* v = radiance.data() + i * 3;
    grey[static_cast<Eigen::Index>(i)] = (static_cast<double>(v[0]) + v[1] + v[2]) / 3.0;
  }
  return grey;
}

void add_pair_triplets(std::span<const PairTerm> pairs, int channel, double weight,
                       std::vector<Eigen::Triplet<double>>& triplets) {
  // w [Q^½ S(q) − Q^-½ S(p)]²: (q,q) += w Q, (p,p) += w / Q, (p,q) = (q,p) += −w.
  for (const PairTerm& pair : pairs) {
    const double q = pair.ratio[channel];
    triplets.emplace_back(pair.q_pixel, pair.q_pixel, weight * q);
    triplets.emplace_back(pair.p_pixel, pair.p_pixel, weight / q);
    if (pair.p_pixel == pair.q_pixel) triplets.emplace_back(pair.p_pixel, pair.p_pixel, -2.0 * weight);
    else triplets.emplace_back(std::max(pair.p_pixel, pair.q_pixel), std::min(pair.p_pixel, pair.q_pixel), -weight);
  }
}

double coherence_energy(const CollectionTerms& terms, std::span<const ImageF> illumination, double weight) {
  double energy = 0.0;
  for (const CoherencePoint& point : terms.coherence)
    for (std::size_t m = 0; m < point.size(); ++m)
      for (std::size_t n = m + 1; n < point.size(); ++n)
        for (int c = 0; c < 3; ++c) {
          const double sm = illumination[point[m].slot].data()[static_cast<std::size_t>(point[m].pixel) * 3 + c];
          const double sn = illumination[point[n].slot].data()[static_cast<std::size_t>(point[n].pixel) * 3 + c];
          const double r = point[m].radiance[c] * sn - point[n].radiance[c] * sm;
          energy += weight * r * r;
        }
  return energy;
}

ImageSystem::ImageSystem(const ImageF& radiance, int slot, const CollectionTerms& terms, const IlluminationOptions& options)
    : terms_(terms),
      options_(options),
      slot_(slot),
      width_(radiance.width()),
      height_(radiance.height()),
      direct_(options.linear_solver.direct(radiance.pixel_count())),
      base_(base_matrix(radiance, options)),
      grey_(grey_target(radiance)) {
  const Eigen::Index n = base_.rows();
  std::vector<Eigen::Triplet<double>> triplets;
  for (int c = 0; c < 3; ++c) {
    triplets.clear();
    add_pair_triplets(terms.pairs[slot], c, options.pairwise_weight, triplets);
    pairs_[c].resize(n, n);
    pairs_[c].setFromTriplets(triplets.begin(), triplets.end());
  }
  for (std::size_t p = 0; p < terms.coherence.size(); ++p)
    for (std::size_t k = 0; k < terms.coherence[p].size(); ++k)
      if (terms.coherence[p][k].slot == slot) links_.push_back({static_cast<int>(p), static_cast<int>(k)});
  for (int c = 0; c < 3; ++c) {
    coherence_diagonal_[c].resize(static_cast<Eigen::Index>(links_.size()));
    for (std::size_t l = 0; l < links_.size(); ++l) {
      const CoherencePoint& point = terms.coherence[links_[l].point];
      double sum = 0.0;
      for (std::size_t k = 0; k < point.size(); ++k)
        if (static_cast<int>(k) != links_[l].observation) sum += point[k].radiance[c] * point[k].radiance[c];
      coherence_diagonal_[c][static_cast<Eigen::Index>(l)] = options.coherence_weight * sum;
    }
  }
  if (!direct_) {
    // One preconditioner for all channels and both phases: the channel-averaged sweep matrix,
    // and for its coarse part the same without pair couplings (their diagonal kept).
    SparseLower mean = base_ + (pairs_[0] + pairs_[1] + pairs_[2]) / 3.0;
    SparseLower local = base_;
    for (int c = 0; c < 3; ++c)
      for (int col = 0; col < pairs_[c].outerSize(); ++col)
        for (SparseLower::InnerIterator it(pairs_[c], col); it; ++it)
          if (it.row() == it.col()) local.coeffRef(col, col) += it.value() / 3.0;
    for (std::size_t l = 0; l < links_.size(); ++l) {
      const int pixel = terms.coherence[links_[l].point][links_[l].observation].pixel;
      const Eigen::Index i = static_cast<Eigen::Index>(l);
      const double diagonal = (coherence_diagonal_[0][i] + coherence_diagonal_[1][i] + coherence_diagonal_[2][i]) / 3.0;
      mean.coeffRef(pixel, pixel) += diagonal;
      local.coeffRef(pixel, pixel) += diagonal;
    }
    preconditioner_ = std::make_unique<TwoLevelPreconditioner>(mean, local, radiance, kCoarseSpacing);
  }
}

ImageSystem::~ImageSystem() = default;

void ImageSystem::multiply(int channel, bool with_coherence, const Eigen::VectorXd& x, Eigen::VectorXd& y) const {
  multiply_lower(base_, x, y);
  y.noalias() += pairs_[channel].selfadjointView<Eigen::Lower>() * x;
  if (!with_coherence) return;
  for (std::size_t l = 0; l < links_.size(); ++l) {
    const int pixel = terms_.coherence[links_[l].point][links_[l].observation].pixel;
    y[pixel] += coherence_diagonal_[channel][static_cast<Eigen::Index>(l)] * x[pixel];
  }
}

Eigen::VectorXd ImageSystem::solve(int channel, bool with_coherence, const Eigen::VectorXd& rhs, const Eigen::VectorXd& guess) {
  if (direct_) {
    auto& factor = factors_[channel];
    if (!factor) factor = std::make_unique<CholeskyFactor>();
    if (!with_coherence || !factor_has_coherence_[channel]) {
      SparseLower matrix = base_ + pairs_[channel];
      if (with_coherence)
        for (std::size_t l = 0; l < links_.size(); ++l) {
          const int pixel = terms_.coherence[links_[l].point][links_[l].observation].pixel;
          matrix.coeffRef(pixel, pixel) += coherence_diagonal_[channel][static_cast<Eigen::Index>(l)];
        }
      factor->factorize(matrix);
      factor_has_coherence_[channel] = with_coherence;
    }
    return factor->solve(rhs);
  }
  Eigen::VectorXd x = guess;
  cg_iterations_ += conjugate_gradient(
      [&](const Eigen::VectorXd& in, Eigen::VectorXd& out) { multiply(channel, with_coherence, in, out); },
      [&](const Eigen::VectorXd& r) { return preconditioner_->apply(r); }, rhs, x, options_.linear_solver.cg_tolerance, options_.linear_solver.cg_max_iterations);
  return x;
}

ImageF ImageSystem::solve_initial() {
  ImageF illumination(width_, height_, 3);
  const Eigen::VectorXd rhs = options_.grayscale_weight * grey_;
  for (int c = 0; c < 3; ++c) set_channel(illumination, c, solve(c, false, rhs, grey_));
  return illumination;
}

Eigen::VectorXd ImageSystem::coherence_rhs(int channel, const std::vector<ImageF>& illumination) const {
  // Eq. 16 differentiated: w_coh I_m(p) Σ_{n≠m} I_n(p) S_n(p).
  Eigen::VectorXd rhs = options_.grayscale_weight * grey_;
  for (const Link& link : links_) {
    const CoherencePoint& point = terms_.coherence[link.point];
    double sum = 0.0;
    for (std::size_t k = 0; k < point.size(); ++k)
      if (static_cast<int>(k) != link.observation)
        sum += point[k].radiance[channel] *
               illumination[point[k].slot].data()[static_cast<std::size_t>(point[k].pixel) * 3 + channel];
    const CoherenceObservation& self = point[link.observation];
    rhs[self.pixel] += options_.coherence_weight * self.radiance[channel] * sum;
  }
  return rhs;
}

void ImageSystem::solve_sweep(int channel, std::vector<ImageF>& illumination) {
  const Eigen::VectorXd rhs = coherence_rhs(channel, illumination);
  const Eigen::VectorXd guess = channel_vector(illumination[slot_], channel);
  set_channel(illumination[slot_], channel, solve(channel, true, rhs, guess));
}

double ImageSystem::single_image_energy(const ImageF& illumination) const {
  double energy = 0.0;
  Eigen::VectorXd y;
  for (int c = 0; c < 3; ++c) {
    const Eigen::VectorXd s = channel_vector(illumination, c);
    multiply(c, false, s, y);
    // sᵀ(w_s M + w_g Id + P)s − 2 w_g gᵀs + w_g gᵀg
    energy += s.dot(y) - 2.0 * options_.grayscale_weight * grey_.dot(s) + options_.grayscale_weight * grey_.squaredNorm();
  }
  return energy;
}

}  // namespace intrinsic::collection::detail
