#include "image_system.hpp"

#include <algorithm>
#include <cmath>
#include <functional>
#include <utility>

#include "intrinsic/collection/matting_laplacian.hpp"
#include "intrinsic/core/error.hpp"
#include "intrinsic/core/parallel.hpp"
#include "intrinsic/solver/intrinsic_solver.hpp"

namespace intrinsic::collection::detail {

Eigen::VectorXd channel_vector(const ImageF& image, int channel) {
  Eigen::VectorXd v(static_cast<Eigen::Index>(image.pixel_count()));
  for (std::size_t i = 0; i < image.pixel_count(); ++i) v[static_cast<Eigen::Index>(i)] = image.data()[i * image.channels() + channel];
  return v;
}

void set_channel(ImageF& image, int channel, const Eigen::VectorXd& values) {
  for (std::size_t i = 0; i < image.pixel_count(); ++i)
    image.data()[i * image.channels() + channel] = static_cast<float>(values[static_cast<Eigen::Index>(i)]);
}

Eigen::Vector3d Footprint::mean(const ImageF& illumination) const {
  Eigen::Vector3d sum = Eigen::Vector3d::Zero();
  for (const int pixel : pixels) {
    const float* v = illumination.data() + static_cast<std::size_t>(pixel) * 3;
    sum += Eigen::Vector3d(v[0], v[1], v[2]);
  }
  return weight * sum;
}

namespace {

Footprint make_footprint(const ImageF& image, int pixel, int radius) {
  Footprint footprint;
  const int x0 = pixel % image.width(), y0 = pixel / image.width();
  for (int y = std::max(0, y0 - radius); y <= std::min(image.height() - 1, y0 + radius); ++y)
    for (int x = std::max(0, x0 - radius); x <= std::min(image.width() - 1, x0 + radius); ++x)
      footprint.pixels.push_back(x + y * image.width());
  footprint.weight = 1.0 / static_cast<double>(footprint.pixels.size());
  return footprint;
}

}  // namespace

CollectionTerms build_terms(const PhotoCollection& collection, std::span<const int> points,
                            std::span<const PairRatio> ratios, const IlluminationOptions& options) {
  const std::vector<int> slot = decomposed_slots(collection);
  CollectionTerms terms;
  const std::size_t slots = collection.decomposed.size();
  terms.footprints.assign(slots, std::vector<Footprint>(collection.points.size()));
  terms.pairs.resize(slots);
  std::vector<std::vector<Eigen::Vector3d>> radiance(slots, std::vector<Eigen::Vector3d>(collection.points.size()));
  // A footprint for every observation of a decomposed photo whose radiance is usable, of every
  // point a pair or `points` names; each point's own entries only, so points go in parallel.
  std::vector<char> used(collection.points.size(), 0);
  const auto use = [&](int point) {
    require(point >= 0 && static_cast<std::size_t>(point) < collection.points.size(),
            "solve_illumination: point index out of range");
    used[static_cast<std::size_t>(point)] = 1;
  };
  for (const PairRatio& ratio : ratios) {
    use(ratio.p);
    use(ratio.q);
  }
  for (const int point : points) use(point);
  parallel_for(static_cast<std::int64_t>(used.size()), [&](std::int64_t first, std::int64_t last) {
    for (std::int64_t point = first; point < last; ++point) {
      if (!used[static_cast<std::size_t>(point)]) continue;
      for (const PointObservation& o : collection.observations[static_cast<std::size_t>(point)]) {
        if (slot[o.photo] < 0 || !terms.footprints[slot[o.photo]][point].pixels.empty()) continue;
        const ImageF& image = collection.photos[o.photo].radiance;
        // I and R at the point's pixel give S there (eq. 7); S is smooth enough over the small
        // footprint for its mean to stand for it, I is not (the footprint may cross an edge).
        const Eigen::Vector3d value = collection.photos[o.photo].radiance_at(o.pixel).cast<double>();
        if (value.minCoeff() < options.min_radiance) continue;
        radiance[slot[o.photo]][point] = value;
        terms.footprints[slot[o.photo]][point] = make_footprint(image, o.pixel, options.footprint_radius);
      }
    }
  });

  std::vector<Eigen::Vector3d> reflectance_ratio(ratios.size());
  std::vector<double> weight(ratios.size());
  for (std::size_t r = 0; r < ratios.size(); ++r) {
    reflectance_ratio[r] = ratios[r].log_ratio.cast<double>().array().exp();
    weight[r] = std::pow(static_cast<double>(ratios[r].inlier_fraction), options.pair_inlier_exponent);
  }
  parallel_for(
      static_cast<std::int64_t>(slots),
      [&](std::int64_t first, std::int64_t last) {
        for (std::int64_t k = first; k < last; ++k)
          for (std::size_t r = 0; r < ratios.size(); ++r) {
            const PairRatio& ratio = ratios[r];
            if (terms.footprints[k][ratio.p].pixels.empty() || terms.footprints[k][ratio.q].pixels.empty()) continue;
            // Eq. 7: Q_j(p,q) = I_j(p)/I_j(q) · R(q)/R(p).
            const Eigen::Vector3d q =
                radiance[k][ratio.p].array() / radiance[k][ratio.q].array() * reflectance_ratio[r].array();
            terms.pairs[k].push_back({ratio.p, ratio.q, q, weight[r]});
          }
      },
      1);
  for (const int point : points) {
    CoherencePoint seen;
    for (std::size_t k = 0; k < slots; ++k)
      if (!terms.footprints[k][point].pixels.empty()) seen.push_back({static_cast<int>(k), point, radiance[k][point]});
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
  for (Eigen::Index i = 0; i < base.rows(); ++i) base.coeffRef(i, i) += options.grey_weight;
  return base;
}

GridStencil<double> base_stencil(const ImageF& radiance, const IlluminationOptions& options) {
  GridStencil<double> base = matting_laplacian_stencil(radiance, options.epsilon);
  base.scale(options.smoothness_weight);
  base.add_to_diagonal(options.grey_weight);
  return base;
}

Eigen::VectorXd grey_target(const CollectionPhoto& photo, GreyTarget target) {
  const ImageF& radiance = photo.radiance;
  const Eigen::Index n = static_cast<Eigen::Index>(radiance.pixel_count());
  Eigen::VectorXd luminance(n);
  for (Eigen::Index i = 0; i < n; ++i) {
    const float* v = radiance.data() + i * 3;
    luminance[i] = (static_cast<double>(v[0]) + v[1] + v[2]) / 3.0;
  }
  if (target == GreyTarget::kLuminance) return luminance;

  ImageF single_image;
  const ImageF* shading = &photo.shading_prior;
  if (target == GreyTarget::kSingleImage) {
    solver::IntrinsicProblem problem;
    problem.image = radiance;
    single_image = solver::decompose(problem).shading;
    shading = &single_image;
  } else {
    require(!photo.shading_prior.empty(),
            "GreyTarget::kShadingPrior: photo " + photo.name + " has no shading prior");
  }
  const int channels = shading->channels();
  Eigen::VectorXd grey(n);
  std::vector<double> reflectance;
  reflectance.reserve(static_cast<std::size_t>(n));
  for (Eigen::Index i = 0; i < n; ++i) {
    const float* s = shading->data() + i * channels;
    grey[i] = channels == 1 ? s[0] : (static_cast<double>(s[0]) + s[1] + s[2]) / 3.0;
    // No shading known there (a prior's sky or masked pixels): the luminance, as kLuminance.
    if (!(grey[i] > 0.0)) grey[i] = luminance[i];
    if (luminance[i] > 0.0 && grey[i] > 0.0) reflectance.push_back(luminance[i] / grey[i]);
  }
  if (reflectance.empty()) return luminance;  // a black photo: nothing to scale by
  const auto middle = reflectance.begin() + static_cast<std::ptrdiff_t>(reflectance.size() / 2);
  std::nth_element(reflectance.begin(), middle, reflectance.end());
  return grey * *middle;
}

void add_difference_triplets(const Footprint& a, double ca, const Footprint* b, double cb, double weight,
                             std::vector<Eigen::Triplet<double>>& triplets, Eigen::Index offset_a, Eigen::Index offset_b) {
  // u = ca·f_a − cb·f_b over the pixels; weight · u uᵀ, lower triangle (duplicates are summed).
  std::vector<std::pair<Eigen::Index, double>> u;
  for (const int pixel : a.pixels) u.emplace_back(offset_a + pixel, ca * a.weight);
  if (b)
    for (const int pixel : b->pixels) u.emplace_back(offset_b + pixel, -cb * b->weight);
  for (const auto& [i, ui] : u)
    for (const auto& [j, uj] : u)
      if (i >= j) triplets.emplace_back(i, j, weight * ui * uj);
}

void add_pair_triplets(std::span<const PairTerm> pairs, std::span<const Footprint> footprints, int channel,
                       double weight, std::vector<Eigen::Triplet<double>>& triplets, Eigen::Index offset) {
  // w [Q^½ S(q) − Q^-½ S(p)]² (eq. 8-9).
  for (const PairTerm& pair : pairs) {
    const double q = pair.ratio[channel];
    add_difference_triplets(footprints[pair.q], std::sqrt(q), &footprints[pair.p], 1.0 / std::sqrt(q),
                            weight * pair.weight, triplets, offset, offset);
  }
}

PointTerms::PointTerms(std::span<const PairTerm> pairs, std::span<const Coherence> coherence,
                       std::span<const Footprint> footprints, double pair_weight) {
  // Footprints in the order of their first pixel, so that the means and the spreading read
  // and write the image in order.
  std::vector<int> used;
  for (const PairTerm& pair : pairs) used.insert(used.end(), {pair.p, pair.q});
  for (const Coherence& c : coherence) used.push_back(c.point);
  const auto key = [&](int point) { return std::pair(footprints[point].pixels.front(), point); };
  std::sort(used.begin(), used.end(), [&](int a, int b) { return key(a) < key(b); });
  used.erase(std::unique(used.begin(), used.end()), used.end());
  std::vector<int> index(footprints.size(), -1);
  start_.push_back(0);
  int extent = 1;  // the most pixel indices a footprint spans
  for (const int point : used) {
    index[point] = static_cast<int>(weight_.size());
    const Footprint& f = footprints[point];
    pixels_.insert(pixels_.end(), f.pixels.begin(), f.pixels.end());
    start_.push_back(static_cast<int>(pixels_.size()));
    weight_.push_back(f.weight);
    extent = std::max(extent, f.pixels.back() - f.pixels.front() + 1);
  }
  const std::size_t count = weight_.size();
  // Pair t's residual in channel c is cq·S̄(q) − cp·S̄(p), cq, cp = √(w_pair w) Q^±½: its
  // gradient adds cq² to q's diagonal, cp² to p's and −cp·cq to the couplings between them.
  pair_diagonal_.assign(3 * count, 0.0);
  coherence_diagonal_.assign(3 * count, 0.0);
  std::vector<std::array<double, 3>> cp(pairs.size()), cq(pairs.size());
  coupling_start_.assign(count + 1, 0);
  for (std::size_t t = 0; t < pairs.size(); ++t) {
    const int p = index[pairs[t].p], q = index[pairs[t].q];
    const double root = std::sqrt(pair_weight * pairs[t].weight);
    for (int c = 0; c < 3; ++c) {
      cq[t][c] = root * std::sqrt(pairs[t].ratio[c]);
      cp[t][c] = root / std::sqrt(pairs[t].ratio[c]);
      pair_diagonal_[3 * q + c] += cq[t][c] * cq[t][c];
      pair_diagonal_[3 * p + c] += cp[t][c] * cp[t][c];
    }
    ++coupling_start_[p + 1];
    ++coupling_start_[q + 1];
  }
  for (std::size_t f = 0; f < count; ++f) coupling_start_[f + 1] += coupling_start_[f];
  coupled_.resize(static_cast<std::size_t>(coupling_start_[count]));
  coupling_.resize(3 * coupled_.size());
  std::vector<int> next(coupling_start_.begin(), coupling_start_.end() - 1);
  for (std::size_t t = 0; t < pairs.size(); ++t) {
    const int p = index[pairs[t].p], q = index[pairs[t].q];
    for (const auto& [row, column] : {std::pair(p, q), std::pair(q, p)}) {
      const int k = next[row]++;
      coupled_[k] = column;
      for (int c = 0; c < 3; ++c) coupling_[3 * k + c] = -cp[t][c] * cq[t][c];
    }
  }
  for (const Coherence& c : coherence)
    for (int ch = 0; ch < 3; ++ch) coherence_diagonal_[3 * index[c.point] + ch] += c.weight[ch];
  constexpr int kBands = 32;
  const int last_first = count > 0 ? pixels_[start_[count - 1]] : 0;
  const int band = std::max(extent, last_first / kBands + 1);
  band_start_.push_back(0);
  for (std::size_t f = 0; f < count; ++f)
    while (pixels_[start_[f]] >= band * static_cast<int>(band_start_.size())) band_start_.push_back(static_cast<int>(f));
  band_start_.push_back(static_cast<int>(count));
  means_.resize(3 * count);
  gradients_.resize(means_.size());
}

void PointTerms::multiply_add(bool with_coherence, const double* x, double* y) const {
  const std::int64_t count = static_cast<std::int64_t>(weight_.size());
  constexpr std::int64_t kParallelFootprints = 4096;
  const auto run = [&](std::int64_t n, const std::function<void(std::int64_t, std::int64_t)>& body, std::int64_t grain) {
    if (count >= kParallelFootprints) parallel_for(n, body, grain);
    else body(0, n);
  };
  run(
      count,
      [&](std::int64_t first, std::int64_t last) {
        for (std::int64_t f = first; f < last; ++f) {
          double sum[3] = {0.0, 0.0, 0.0};
          for (int k = start_[f]; k < start_[f + 1]; ++k)
            for (int c = 0; c < 3; ++c) sum[c] += x[3 * pixels_[k] + c];
          for (int c = 0; c < 3; ++c) means_[3 * f + c] = weight_[f] * sum[c];
        }
      },
      1024);
  run(
      count,
      [&](std::int64_t first, std::int64_t last) {
        for (std::int64_t f = first; f < last; ++f)
          for (int c = 0; c < 3; ++c) {
            double g = (pair_diagonal_[3 * f + c] + (with_coherence ? coherence_diagonal_[3 * f + c] : 0.0)) *
                       means_[3 * f + c];
            for (int k = coupling_start_[f]; k < coupling_start_[f + 1]; ++k)
              g += coupling_[3 * k + c] * means_[3 * coupled_[k] + c];
            gradients_[3 * f + c] = weight_[f] * g;
          }
      },
      1024);
  // Footprints overlap: bands of even index first, then odd, each band's footprints in order.
  const std::int64_t bands = static_cast<std::int64_t>(band_start_.size()) - 1;
  for (int parity = 0; parity < 2; ++parity)
    run(
        (bands - parity + 1) / 2,
        [&](std::int64_t first, std::int64_t last) {
          for (std::int64_t b = 2 * first + parity; b < 2 * last + parity; b += 2)
            for (int f = band_start_[b]; f < band_start_[b + 1]; ++f)
              for (int k = start_[f]; k < start_[f + 1]; ++k)
                for (int c = 0; c < 3; ++c) y[3 * pixels_[k] + c] += gradients_[3 * f + c];
        },
        1);
}

void PointTerms::add_footprint_blocks(GridStencil<double>& stencil) const {
  // Per footprint, the channel mean of its diagonal: of Σ over its terms of the coefficient².
  for (std::size_t f = 0; f < weight_.size(); ++f) {
    double scale = 0.0;
    for (int c = 0; c < 3; ++c) scale += (pair_diagonal_[3 * f + c] + coherence_diagonal_[3 * f + c]) / 3.0;
    add_footprint_block(stencil, std::span(pixels_).subspan(start_[f], start_[f + 1] - start_[f]), weight_[f], scale);
  }
}

void PointTerms::add_cell_galerkin(const CellCorrection& cells, std::array<Eigen::MatrixXd, 3>& galerkin) const {
  // Πᵀ of each footprint's averaging row: its weight times the model summed per cell.
  struct Entry {
    int unknown = 0;  // of the cell's first model term
    Eigen::Vector4d value;
  };
  std::vector<std::vector<Entry>> rows(weight_.size());
  for (std::size_t f = 0; f < weight_.size(); ++f)
    for (int k = start_[f]; k < start_[f + 1]; ++k) {
      const int unknown = 4 * cells.cell(pixels_[k]);
      const Eigen::Vector4d value = weight_[f] * cells.model(pixels_[k]);
      auto it = std::find_if(rows[f].begin(), rows[f].end(), [&](const Entry& e) { return e.unknown == unknown; });
      if (it == rows[f].end()) rows[f].push_back({unknown, value});
      else it->value += value;
    }
  const auto add = [&](std::size_t f, std::size_t g, int c, double scale) {
    for (const Entry& a : rows[f])
      for (const Entry& b : rows[g])
        galerkin[c].block<4, 4>(a.unknown, b.unknown) += scale * a.value * b.value.transpose();
  };
  for (std::size_t f = 0; f < weight_.size(); ++f)
    for (int c = 0; c < 3; ++c) {
      add(f, f, c, pair_diagonal_[3 * f + c]);
      for (int k = coupling_start_[f]; k < coupling_start_[f + 1]; ++k)
        add(f, static_cast<std::size_t>(coupled_[k]), c, coupling_[3 * k + c]);
    }
}

void add_footprint_block(GridStencil<double>& stencil, std::span<const int> pixels, double weight, double scale) {
  const int width = stencil.width();
  const double value = scale * weight * weight;
  // A footprint is a rectangle: its first pixel the top left, its last the bottom right.
  const bool fits = pixels.back() / width - pixels.front() / width <= 2 && pixels.back() % width - pixels.front() % width <= 2;
  for (std::size_t i = 0; i < pixels.size(); ++i)
    for (std::size_t j = i; j < (fits ? pixels.size() : i + 1); ++j) {
      const int dy = pixels[j] / width - pixels[i] / width, dx = pixels[j] % width - pixels[i] % width;
      stencil.coefficient(GridStencil<double>::slot_of(dy, dx), pixels[i]) += value;
    }
}

double pair_energy(std::span<const PairTerm> pairs, std::span<const Footprint> footprints, const ImageF& illumination,
                   int channel, double weight) {
  double energy = 0.0;
  for (const PairTerm& pair : pairs) {
    const double q = pair.ratio[channel];
    const double r = std::sqrt(q) * footprints[pair.q].mean(illumination)[channel] -
                     footprints[pair.p].mean(illumination)[channel] / std::sqrt(q);
    energy += weight * pair.weight * r * r;
  }
  return energy;
}

CoherenceMeans::CoherenceMeans(const CollectionTerms& terms, std::span<const ImageF> illumination)
    : terms_(terms), by_slot_(terms.footprints.size()) {
  offset_.reserve(terms.coherence.size());
  std::size_t size = 0;
  for (const CoherencePoint& point : terms.coherence) {
    offset_.push_back(size);
    for (const CoherenceObservation& o : point) by_slot_[o.slot].emplace_back(size++, o.point);
  }
  means_.resize(size);
  for (std::size_t k = 0; k < illumination.size(); ++k) refresh(static_cast<int>(k), illumination[k]);
}

void CoherenceMeans::refresh(int slot, const ImageF& illumination) {
  const std::vector<std::pair<std::size_t, int>>& entries = by_slot_[slot];
  parallel_for(
      static_cast<std::int64_t>(entries.size()),
      [&](std::int64_t first, std::int64_t last) {
        for (std::int64_t e = first; e < last; ++e) {
          const auto [index, point] = entries[static_cast<std::size_t>(e)];
          means_[index] = terms_.footprints[slot][point].mean(illumination);
        }
      },
      4096);
}

double coherence_energy(const CollectionTerms& terms, const CoherenceMeans& means, double weight) {
  const auto points = [&](std::int64_t first, std::int64_t last) {
    double energy = 0.0;
    for (std::int64_t p = first; p < last; ++p) {
      const CoherencePoint& point = terms.coherence[static_cast<std::size_t>(p)];
      for (std::size_t m = 0; m < point.size(); ++m)
        for (std::size_t n = m + 1; n < point.size(); ++n)
          for (int c = 0; c < 3; ++c) {
            const double r = point[m].radiance[c] * means.mean(p, n)[c] - point[n].radiance[c] * means.mean(p, m)[c];
            energy += weight * r * r;
          }
    }
    return energy;
  };
  return parallel_reduce(static_cast<std::int64_t>(terms.coherence.size()), 0.0, points, std::plus<double>(), 1024);
}

namespace {

// Threads pay off for photo-sized systems only; tiny ones would spend more waking them.
constexpr std::size_t kParallelPixels = 16384;

Eigen::VectorXd interleaved(const ImageF& image) {
  return Eigen::Map<const Eigen::VectorXf>(image.data(), static_cast<Eigen::Index>(image.size())).cast<double>();
}

void set_interleaved(ImageF& image, const Eigen::VectorXd& values) {
  Eigen::Map<Eigen::VectorXf>(image.data(), static_cast<Eigen::Index>(image.size())) = values.cast<float>();
}

}  // namespace

ImageSystem::ImageSystem(const CollectionPhoto& photo, int slot, const CollectionTerms& terms,
                         const IlluminationOptions& options, FactorBudget* budget)
    : terms_(terms),
      options_(options),
      name_(photo.name),
      budget_(budget),
      slot_(slot),
      width_(photo.radiance.width()),
      height_(photo.radiance.height()),
      direct_(options.linear_solver.direct(photo.radiance.pixel_count())),
      base_(base_stencil(photo.radiance, options)),
      grey_(grey_target(photo, options.grey_target)) {
  for (std::size_t p = 0; p < terms.coherence.size(); ++p)
    for (std::size_t k = 0; k < terms.coherence[p].size(); ++k)
      if (terms.coherence[p][k].slot == slot) links_.push_back({static_cast<int>(p), static_cast<int>(k)});
  // Eq. 16: per link, w_coh Σ_{n≠m} I_n² times the footprint's outer product.
  for (int c = 0; c < 3; ++c) {
    coherence_weight_[c].resize(static_cast<Eigen::Index>(links_.size()));
    for (std::size_t l = 0; l < links_.size(); ++l) {
      const CoherencePoint& point = terms.coherence[links_[l].point];
      double sum = 0.0;
      for (std::size_t k = 0; k < point.size(); ++k)
        if (static_cast<int>(k) != links_[l].observation) sum += point[k].radiance[c] * point[k].radiance[c];
      coherence_weight_[c][static_cast<Eigen::Index>(l)] = options.coherence_weight * sum;
    }
  }
  std::vector<PointTerms::Coherence> coherence(links_.size());
  for (std::size_t l = 0; l < links_.size(); ++l) {
    coherence[l].point = terms.coherence[links_[l].point][links_[l].observation].point;
    for (int c = 0; c < 3; ++c) coherence[l].weight[c] = coherence_weight_[c][static_cast<Eigen::Index>(l)];
  }
  point_terms_ = PointTerms(terms.pairs[slot], coherence, terms.footprints[slot], options.pairwise_weight);
  if (!direct_) {
    // One preconditioner for all channels and both phases: the channel-averaged sweep matrix
    // without the pair terms' couplings between their two footprints (see PointTerms). What
    // is left couples pixels of one footprint only, and fits the stencil.
    GridStencil<double> local = base_;
    point_terms_.add_footprint_blocks(local);
    // The sweep matrix bounds the initialisation's (their difference, the coherence terms, is
    // semidefinite), so the smoother's estimate from it serves both phases.
    preconditioner_ = std::make_unique<TwoLevelPreconditioner>(
        local, photo.radiance, options.linear_solver.coarse_spacing,
        [this](const double* in, double* out) { multiply(true, in, out); });
    // The cells serve the initialisation only: with them in the sweeps too, at 200 k dense
    // points, the sweeps took 20% longer for no fewer CG iterations in all (1715 against 1674).
    const double pairs_per_pixel =
        static_cast<double>(terms.pairs[slot].size()) / static_cast<double>(photo.radiance.pixel_count());
    if (options.linear_solver.cell_spacing > 0 && pairs_per_pixel >= options.linear_solver.cell_min_pairs_per_pixel) {
      cells_ = std::make_unique<CellCorrection>(photo.radiance, options.linear_solver.cell_spacing);
      const Eigen::MatrixXd base = cell_galerkin_matrix(base_, *cells_);
      std::array<Eigen::MatrixXd, 3> galerkin{base, base, base};
      point_terms_.add_cell_galerkin(*cells_, galerkin);
      if (!cells_->factorize(galerkin)) cells_.reset();  // the preconditioner works without them
    }
  }
}

ImageSystem::~ImageSystem() = default;

const Footprint& ImageSystem::link_footprint(const Link& link) const {
  const CoherenceObservation& self = terms_.coherence[link.point][link.observation];
  return terms_.footprints[slot_][self.point];
}

void ImageSystem::multiply(bool with_coherence, const double* x, double* y) const {
  base_.multiply<3>(x, y, false);
  point_terms_.multiply_add(with_coherence, x, y);
}

Eigen::VectorXd ImageSystem::solve_direct(int channel, bool with_coherence, const Eigen::VectorXd& rhs) {
  auto& factor = factors_[channel];
  if (!factor) factor = std::make_unique<CholeskyFactor>();
  if (!with_coherence || !factor_has_coherence_[channel]) {
    // The coherence blocks are always in the pattern (zero weight in the initialisation), so
    // the symbolic analysis of the first factorisation serves both.
    std::vector<Eigen::Triplet<double>> triplets;
    add_pair_triplets(terms_.pairs[slot_], terms_.footprints[slot_], channel, options_.pairwise_weight, triplets);
    for (std::size_t l = 0; l < links_.size(); ++l)
      add_difference_triplets(link_footprint(links_[l]), 1.0, nullptr, 0.0,
                              with_coherence ? coherence_weight_[channel][static_cast<Eigen::Index>(l)] : 0.0, triplets);
    const Eigen::Index n = static_cast<Eigen::Index>(width_) * height_;
    SparseLower couplings(n, n);
    couplings.setFromTriplets(triplets.begin(), triplets.end());
    factor->factorize(base_.to_sparse_lower(couplings), budget_, name_ + ", channel " + std::to_string(channel));
    factor_has_coherence_[channel] = with_coherence;
  }
  return factor->solve(rhs);
}

Eigen::VectorXd ImageSystem::solve(bool with_coherence, const Eigen::VectorXd& rhs, const Eigen::VectorXd& guess) {
  if (direct_) {
    Eigen::VectorXd x(rhs.size());
    const Eigen::Index n = rhs.size() / 3;
    const auto channels = [&](std::int64_t first, std::int64_t last) {
      for (std::int64_t c = first; c < last; ++c) {
        const Eigen::VectorXd s =
            solve_direct(static_cast<int>(c), with_coherence, Eigen::Map<const Eigen::VectorXd, 0, Eigen::InnerStride<3>>(rhs.data() + c, n));
        Eigen::Map<Eigen::VectorXd, 0, Eigen::InnerStride<3>>(x.data() + c, n) = s;
      }
    };
    if (static_cast<std::size_t>(n) >= kParallelPixels) parallel_for(3, channels, 1);
    else channels(0, 3);
    return x;
  }
  Eigen::VectorXd x = guess;
  const BlockOperator system = [&](const double* in, double* out) { multiply(with_coherence, in, out); };
  const double tolerance = with_coherence        ? options_.linear_solver.sweep_cg_tolerance
                           : options_.sweeps > 0 ? options_.linear_solver.init_cg_tolerance
                                                 : options_.linear_solver.cg_tolerance;
  const int max_iterations = options_.linear_solver.cg_max_iterations;
  const CgResult cg = conjugate_gradient<3>(
      system,
      [&](const double* r, double* z) { preconditioner_->apply(system, r, z, with_coherence ? nullptr : cells_.get()); },
      rhs, x, tolerance, max_iterations);
  cg_iterations_ += cg.iterations;
  if (!cg.converged) {
    const std::string stage = with_coherence ? "sweep " + std::to_string(sweeps_ + 1) : "initialisation";
    termination_.merge({TerminationType::kNoConvergence,
                        name_ + ", " + stage + ": " + describe_no_convergence(cg, max_iterations, tolerance)});
  }
  return x;
}

ImageF ImageSystem::solve_initial() {
  ImageF illumination(width_, height_, 3);
  Eigen::VectorXd rhs(3 * grey_.size()), guess(3 * grey_.size());
  for (Eigen::Index i = 0; i < grey_.size(); ++i)
    for (int c = 0; c < 3; ++c) {
      rhs[3 * i + c] = options_.grey_weight * grey_[i];
      guess[3 * i + c] = grey_[i];
    }
  set_interleaved(illumination, solve(false, rhs, guess));
  return illumination;
}

Eigen::VectorXd ImageSystem::coherence_rhs(const CoherenceMeans& means) const {
  // Eq. 16 differentiated: w_coh I_m(p) Σ_{n≠m} I_n(p) S_n(p), spread over the footprint.
  Eigen::VectorXd rhs(3 * grey_.size());
  for (Eigen::Index i = 0; i < grey_.size(); ++i)
    for (int c = 0; c < 3; ++c) rhs[3 * i + c] = options_.grey_weight * grey_[i];
  // Each link's value per pixel of its footprint, in parallel; spread in link order.
  std::vector<Eigen::Vector3d> values(links_.size());
  const auto links = [&](std::int64_t first, std::int64_t last) {
    for (std::int64_t l = first; l < last; ++l) {
      const Link& link = links_[static_cast<std::size_t>(l)];
      const CoherencePoint& point = terms_.coherence[link.point];
      Eigen::Vector3d sum = Eigen::Vector3d::Zero();
      for (std::size_t k = 0; k < point.size(); ++k)
        if (static_cast<int>(k) != link.observation)
          sum += point[k].radiance.cwiseProduct(means.mean(static_cast<std::size_t>(link.point), k));
      for (int c = 0; c < 3; ++c)
        values[static_cast<std::size_t>(l)][c] =
            options_.coherence_weight * point[link.observation].radiance[c] * sum[c] * link_footprint(link).weight;
    }
  };
  parallel_for(static_cast<std::int64_t>(links_.size()), links, 1024);
  for (std::size_t l = 0; l < links_.size(); ++l)
    for (const int pixel : link_footprint(links_[l]).pixels)
      for (int c = 0; c < 3; ++c) rhs[3 * pixel + c] += values[l][c];
  return rhs;
}

void ImageSystem::solve_sweep(std::vector<ImageF>& illumination, CoherenceMeans& means) {
  const Eigen::VectorXd rhs = coherence_rhs(means);
  set_interleaved(illumination[slot_], solve(true, rhs, interleaved(illumination[slot_])));
  means.refresh(slot_, illumination[slot_]);
  ++sweeps_;
}

std::size_t ImageSystem::replace_non_positive(ImageF& illumination) const {
  std::size_t count = 0;
  for (std::size_t i = 0; i < illumination.pixel_count(); ++i) {
    float* value = illumination.data() + 3 * i;
    if (value[0] > 0.0f && value[1] > 0.0f && value[2] > 0.0f) continue;
    value[0] = value[1] = value[2] = static_cast<float>(grey_[static_cast<Eigen::Index>(i)]);
    ++count;
  }
  return count;
}

double ImageSystem::single_image_energy(const ImageF& illumination) const {
  const Eigen::VectorXd s = interleaved(illumination);
  Eigen::VectorXd y(s.size());
  multiply(false, s.data(), y.data());
  // Per channel sᵀ(w_s M + w_g Id + P)s − 2 w_g gᵀs + w_g gᵀg.
  double energy = s.dot(y);
  for (Eigen::Index i = 0; i < grey_.size(); ++i)
    for (int c = 0; c < 3; ++c) energy -= 2.0 * options_.grey_weight * grey_[i] * s[3 * i + c];
  return energy + 3.0 * options_.grey_weight * grey_.squaredNorm();
}

}  // namespace intrinsic::collection::detail
