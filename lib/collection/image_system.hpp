#pragma once

#include <array>
#include <memory>
#include <span>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "intrinsic/collection/illumination_solver.hpp"
#include "intrinsic/core/image.hpp"
#include "spd_solve.hpp"

namespace intrinsic::collection::detail {

// Where a point's illumination is read in a photo: the mean of S over the point's pixel and its
// neighbours within IlluminationOptions::footprint_radius (clipped at the border).
struct Footprint {
  std::vector<int> pixels;
  double weight = 1.0;  // of each pixel: 1 / pixels.size()

  Eigen::Vector3d mean(const ImageF& illumination) const;  // of all three channels
};

// Eq. 8 in one photo: S(p) = Q_c S(q) per channel, S read over the points' footprints.
struct PairTerm {
  int p = 0;  // point indices into the photo's footprints
  int q = 0;
  Eigen::Vector3d ratio = Eigen::Vector3d::Ones();  // Q_j(p, q) per channel (eq. 7)
  double weight = 1.0;  // relative to the pairwise weight: inlier fraction ^ pair_inlier_exponent
};

// One point as the decomposed photos see it, for the coherence term.
struct CoherenceObservation {
  int slot = 0;   // position in PhotoCollection::decomposed
  int point = 0;  // its footprint is CollectionTerms::footprints[slot][point]
  Eigen::Vector3d radiance = Eigen::Vector3d::Zero();  // at the point's pixel
};
using CoherencePoint = std::vector<CoherenceObservation>;

// The terms of every decomposed photo: eq. 8 pair terms per photo and the coherence points.
struct CollectionTerms {
  // footprints[slot][point]: empty when the photo does not see the point (usably).
  std::vector<std::vector<Footprint>> footprints;
  std::vector<std::vector<PairTerm>> pairs;  // per slot
  std::vector<CoherencePoint> coherence;     // points seen (usably) by >= 2 decomposed photos
  std::size_t coherence_terms = 0;
};

CollectionTerms build_terms(const PhotoCollection& collection, std::span<const int> points,
                            std::span<const PairRatio> ratios, const IlluminationOptions& options);

// w_smooth M + w_gray Id (lower triangle), the channel-independent part of a photo's matrix.
SparseLower base_matrix(const ImageF& radiance, const IlluminationOptions& options);
// The same as a stencil.
GridStencil<double> base_stencil(const ImageF& radiance, const IlluminationOptions& options);
// The eq. 12 target G per pixel (see GreyTarget).
// Throws InvalidArgument for kShadingPrior when the photo has no prior.
Eigen::VectorXd grey_target(const CollectionPhoto& photo, GreyTarget target);
// Adds w_pair · eq. 8 of channel c as lower-triangle triplets, pixel indices shifted by `offset`.
void add_pair_triplets(std::span<const PairTerm> pairs, std::span<const Footprint> footprints, int channel,
                       double weight, std::vector<Eigen::Triplet<double>>& triplets, Eigen::Index offset = 0);
// Adds weight · (a·S(footprint a) − b·S(footprint b))² as lower-triangle triplets (b may be null).
void add_difference_triplets(const Footprint& a, double ca, const Footprint* b, double cb, double weight,
                             std::vector<Eigen::Triplet<double>>& triplets, Eigen::Index offset_a = 0,
                             Eigen::Index offset_b = 0);
// Adds scale · u uᵀ to `stencil`, u = `weight` on a footprint's pixels (increasing) and 0
// elsewhere; only the diagonal of it for a footprint wider than the stencil's reach (3x3).
void add_footprint_block(GridStencil<double>& stencil, std::span<const int> pixels, double weight, double scale);

// A photo's pair terms (eq. 8) and coherence terms (eq. 16) as an operator on its illumination,
// applied without forming their matrix: the footprint means of S, each term's gradient with
// respect to them, spread back over the footprints. The pair matrix has a dense block between
// the footprints of every pair (324 entries a term and channel for 3x3 footprints): with dense
// points (100 k pair terms a photo) those took gigabytes; the means read each footprint once.
class PointTerms {
 public:
  // The coherence term of one footprint: weight_c · S̄_c², S̄ the mean over the footprint.
  struct Coherence {
    int point = 0;
    Eigen::Vector3d weight = Eigen::Vector3d::Zero();
  };
  PointTerms() = default;
  // `footprints`: the photo's, by point; `pair_weight`: w_pair (each term further by its
  // PairTerm::weight).
  PointTerms(std::span<const PairTerm> pairs, std::span<const Coherence> coherence, std::span<const Footprint> footprints,
             double pair_weight);
  // y += (P + C) x on 3 interleaved channels, each with its own ratios and weights; C only
  // `with_coherence`. One call at a time (the means are a shared work buffer).
  void multiply_add(bool with_coherence, const double* x, double* y) const;
  // Adds the channel-averaged terms' couplings within each footprint to `stencil`: all of the
  // coherence terms, and the pair terms without the couplings between a pair's two footprints
  // (add_footprint_block). For a preconditioner.
  void add_footprint_blocks(GridStencil<double>& stencil) const;
  // Adds ΠᵀPΠ per channel to `galerkin`, P the pair terms, Π that of `cells`.
  void add_cell_galerkin(const CellCorrection& cells, std::array<Eigen::MatrixXd, 3>& galerkin) const;

 private:
  // The footprints the terms read, each once, ordered by first pixel; flattened.
  std::vector<int> start_, pixels_;
  std::vector<double> weight_;
  // The terms on the footprint means S̄, 3 channels interleaved: the gradient of footprint f is
  // diagonal_f S̄_f + Σ coupling_fg S̄_g (the pair terms; the coherence terms' own diagonal
  // with_coherence), by rows, so that footprints are processed in parallel without scattering.
  std::vector<double> pair_diagonal_, coherence_diagonal_;
  std::vector<int> coupling_start_, coupled_;
  std::vector<double> coupling_;
  // Bands of footprints by first pixel, each band longer than any footprint: bands of one
  // parity never write the same pixel, so each parity spreads its bands in parallel.
  std::vector<int> band_start_;
  mutable std::vector<double> means_, gradients_;  // 3 per footprint: work buffers
};

// The single-image pair energy of one channel.
double pair_energy(std::span<const PairTerm> pairs, std::span<const Footprint> footprints, const ImageF& illumination,
                   int channel, double weight);

// The footprint means S̄ of every coherence observation, refreshed photo by photo. A sweep's
// right-hand side reads the other photos' means, which change only when those photos are solved:
// reading them here, each footprint is summed once per solve of its photo instead of once per
// solve of every other photo that sees its point.
class CoherenceMeans {
 public:
  // The means of the given illuminations (one per slot).
  CoherenceMeans(const CollectionTerms& terms, std::span<const ImageF> illumination);
  // Recomputes the means of photo `slot`'s observations from its illumination.
  void refresh(int slot, const ImageF& illumination);
  // Of observation k of coherence point p.
  const Eigen::Vector3d& mean(std::size_t p, std::size_t k) const { return means_[offset_[p] + k]; }

 private:
  const CollectionTerms& terms_;
  std::vector<std::size_t> offset_;   // per coherence point, into means_
  std::vector<Eigen::Vector3d> means_;
  std::vector<std::vector<std::pair<std::size_t, int>>> by_slot_;  // (index into means_, point)
};

// Eq. 14, summed over points, photo pairs and channels, of the illuminations whose means are given.
double coherence_energy(const CollectionTerms& terms, const CoherenceMeans& means, double weight);

// The linear system of one decomposed photo (Sec. 5.4). Its matrix per channel, with and
// without the coherence diagonal, is fixed at construction; solves only change right-hand sides.
// The three channels' systems share the smoothness and grey terms and differ in the pair ratios
// and coherence weights; they are solved together (values interleaved per pixel, see
// spd_solve.hpp), so that the shared matrix and preconditioner are read once for all three.
class ImageSystem {
 public:
  // `budget`: where the direct factors reserve their bytes (may be null: no bound).
  ImageSystem(const CollectionPhoto& photo, int slot, const CollectionTerms& terms, const IlluminationOptions& options,
              FactorBudget* budget = nullptr);
  ~ImageSystem();
  ImageSystem(const ImageSystem&) = delete;
  ImageSystem& operator=(const ImageSystem&) = delete;

  // The single-image initialisation (pairs, smoothness, grey terms), all channels.
  ImageF solve_initial();
  // Eq. 16 Gauss–Seidel update of illumination[slot], all channels, with the other photos fixed
  // (their means read from `means`); then refreshes this photo's means.
  void solve_sweep(std::vector<ImageF>& illumination, CoherenceMeans& means);
  // The single-image terms' energy of an illumination of this photo.
  double single_image_energy(const ImageF& illumination) const;
  // Sets every pixel of the illumination with a channel that is not positive to the grey
  // target there, in all three channels; returns how many there were.
  std::size_t replace_non_positive(ImageF& illumination) const;

  bool direct() const { return direct_; }
  long cg_iterations() const { return cg_iterations_; }
  // Convergence unless a CG solve stopped at its iteration limit (the message names the photo
  // and the stage); the solves' results are kept either way.
  const Termination& termination() const { return termination_; }

 private:
  // Right-hand sides and products on the three channels, interleaved.
  Eigen::VectorXd coherence_rhs(const CoherenceMeans& means) const;
  void multiply(bool with_coherence, const double* x, double* y) const;
  Eigen::VectorXd solve(bool with_coherence, const Eigen::VectorXd& rhs, const Eigen::VectorXd& guess);
  Eigen::VectorXd solve_direct(int channel, bool with_coherence, const Eigen::VectorXd& rhs);

  struct Link {
    int point = 0;        // index into CollectionTerms::coherence
    int observation = 0;  // this photo's entry in it
  };
  const Footprint& link_footprint(const Link& link) const;

  const CollectionTerms& terms_;
  IlluminationOptions options_;
  std::string name_;  // the photo's
  FactorBudget* budget_;
  int slot_;
  int width_, height_;
  bool direct_;
  GridStencil<double> base_;  // w_smooth M + w_gray Id
  Eigen::VectorXd grey_;
  PointTerms point_terms_;  // w_pair · eq. 8 and w_coh · eq. 16
  std::vector<Link> links_;
  std::array<Eigen::VectorXd, 3> coherence_weight_;  // w_coh Σ_{n≠m} I_n², per link
  std::array<std::unique_ptr<CholeskyFactor>, 3> factors_;  // direct: the sweep matrices
  std::array<bool, 3> factor_has_coherence_{};
  std::unique_ptr<TwoLevelPreconditioner> preconditioner_;  // iterative
  std::unique_ptr<CellCorrection> cells_;  // iterative, with cells: for the initialisation
  long cg_iterations_ = 0;
  int sweeps_ = 0;  // solved so far
  Termination termination_;
};

// Channel c of an image as a vector, and back.
Eigen::VectorXd channel_vector(const ImageF& image, int channel);
void set_channel(ImageF& image, int channel, const Eigen::VectorXd& values);

}  // namespace intrinsic::collection::detail
