#pragma once

#include <cstddef>
#include <functional>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "intrinsic/collection/linear_solver.hpp"
#include "intrinsic/collection/photo_collection.hpp"
#include "intrinsic/collection/reflectance_ratios.hpp"
#include "intrinsic/core/image.hpp"
#include "intrinsic/core/termination.hpp"

namespace intrinsic::collection {

// The multi-image guided decomposition (Laffont et al. 2012, Sec. 5): RGB illumination S_j per
// pixel of each decomposed photo j minimising
// (S_j(p): S over the point's footprint, see footprint_radius)
//   E = w_pair Σ_j Σ_(p,q) [Q_j^½ S_j(q) − Q_j^-½ S_j(p)]²          (eq. 8-9, per channel)
//     + w_smooth Σ_j Σ_c S_jcᵀ M_j S_jc                              (eq. 10-11, matting Laplacian)
//     + w_gray Σ_j Σ_x Σ_c (S_jc(x) − G_j(x))²                       (eq. 12, G: see GreyTarget)
//     + w_coh Σ_p Σ_{m<n} Σ_c (I_m(p) S_n(p) − I_n(p) S_m(p))²        (eq. 14)
// with Q_j(p,q) = I_j(p)/I_j(q) · R(q)/R(p) (eq. 7). Each photo is first solved with its
// single-image terms only; then block Gauss–Seidel sweeps solve one photo at a time with the
// others fixed, the coherence term reduced to one term per point and photo (eq. 15-16).
// What the eq. 12 term pulls each photo's illumination towards, G_j(x) above. It is what decides
// the pixels that no point constrains, and with a sparse reconstruction that is most of them.
//   kLuminance    the paper's: the mean of the radiance channels. The matting Laplacian is
//                 zero on it (it is an affine function of the colour), so unconstrained pixels
//                 get S = luminance and an albedo of chromaticity alone: every texture lands in
//                 the illumination.
//   kSingleImage  the single-image solver's grey shading of the photo (solver::decompose with
//                 its defaults), scaled so that the median grey reflectance is 1 as with
//                 kLuminance. Unconstrained pixels follow that decomposition; the pairs and the
//                 coherence term still decide where they reach (the default: docs/design-notes.md).
//   kShadingPrior the photo's CollectionPhoto::shading_prior, scaled as kSingleImage: the grey
//                 shading of whatever single-image method the caller trusts more. Pixels where
//                 it is not positive (sky, masked out) take the luminance.
enum class GreyTarget { kLuminance, kSingleImage, kShadingPrior };

// The target named "luminance", "single-image" or "shading-prior" (as intrinsic-collection's
// --grey-target); InvalidArgument for any other name.
GreyTarget parse_grey_target(std::string_view name);

struct IlluminationOptions {
  double pairwise_weight = 1.0;
  // Each pair's term is further weighted by its inlier fraction (the share of its observations
  // within max_log_deviation of the median ratio, eq. 6) to this power; 0 gives the paper's
  // uniform weights. A pair that passes the reliability test with half of its photos against
  // it still carries a wrong ratio now and then (shadow edges, inter-reflections), which would
  // print as texture into the illumination (docs/design-notes.md).
  double pair_inlier_exponent = 4.0;
  double smoothness_weight = 1.0;
  double grey_weight = 1e-3;
  GreyTarget grey_target = GreyTarget::kSingleImage;
  double coherence_weight = 10.0;
  double epsilon = 1e-6;  // matting-Laplacian regularisation
  int sweeps = 4;
  // Pairwise and coherence terms skip a photo's observation of a point where a channel of the
  // radiance is below this.
  float min_radiance = 1e-3f;
  // A point's S in a photo is the mean over the (2r+1)² pixels around its pixel rather than the
  // one pixel (r = 0, the paper's formulation); I stays the point pixel's. With a sparse reconstruction a point
  // is an isolated pixel, and one-pixel constraints are met by a spike of S at that pixel that
  // the smoothness prior barely resists; the mean over a small footprint cannot be met that
  // way, so the constraints propagate. A COLMAP point stands for a surface patch anyway.
  int footprint_radius = 1;
  LinearSolverOptions linear_solver;

  void validate() const;  // throws InvalidArgument naming the bad field
};

struct IlluminationSummary {
  // Convergence, or no convergence when a CG solve stopped at cg_max_iterations: its last
  // iterate is kept and the sweeps go on from it (the message names each photo and stage).
  Termination termination;
  // The full energy E after the initialisation (index 0) and after each sweep.
  std::vector<double> energy;
  std::size_t pairwise_terms = 0;    // (pair, photo) terms over the decomposed photos
  std::size_t coherence_points = 0;  // points with a coherence term (seen by >= 2 decomposed photos)
  std::size_t coherence_terms = 0;   // (point, photo) terms of eq. 16
  double setup_seconds = 0.0;        // building and factorising the systems
  double init_seconds = 0.0;
  std::vector<double> sweep_seconds;
  bool direct = false;               // CHOLMOD (else preconditioned CG)
  long cg_iterations = 0;            // total, when iterative
  // Pixels of the solution with a channel that was not positive, set to the grey target G_j(x)
  // after the last sweep: a physical illumination for image / illumination.
  std::size_t non_positive_pixels = 0;

  std::string brief() const;
};

struct IlluminationResult {
  std::vector<ImageF> illumination;  // per decomposed photo, 3 channels, in collection.decomposed order
  IlluminationSummary summary;
};

// Called with (stage, done, total) as the work advances: stage is "setup", "init" or "sweep N".
using ProgressCallback = std::function<void(const std::string& stage, std::size_t done, std::size_t total)>;

// `points`: the points that carry coherence terms (the resampled ones); `ratios`: the reliable
// pairs. The illumination after the sweeps, except that pixels with a channel <= 0 take the
// grey target (IlluminationSummary::non_positive_pixels). Throws InvalidArgument for invalid
// options or indices out of range.
IlluminationResult solve_illumination(const PhotoCollection& collection, std::span<const int> points,
                                      std::span<const PairRatio> ratios, const IlluminationOptions& options = {},
                                      const ProgressCallback& progress = {});

// The energy E above of given illuminations (in collection.decomposed order).
double illumination_energy(const PhotoCollection& collection, std::span<const int> points,
                           std::span<const PairRatio> ratios, std::span<const ImageF> illumination,
                           const IlluminationOptions& options = {});

// The minimiser of E over all decomposed photos at once: one sparse system with every
// photo's pixels and the eq. 14 coherence terms between every pair of photos, solved by
// CHOLMOD per channel. For small collections only (a reference for the sweeps).
std::vector<ImageF> solve_illumination_jointly(const PhotoCollection& collection, std::span<const int> points,
                                               std::span<const PairRatio> ratios,
                                               const IlluminationOptions& options = {});

// Reflectance = radiance / illumination per channel (illumination floored at 1e-4 so that a
// non-positive value gives a finite, bright albedo rather than a division by zero).
ImageF reflectance_from_illumination(const ImageF& radiance, const ImageF& illumination);

}  // namespace intrinsic::collection
