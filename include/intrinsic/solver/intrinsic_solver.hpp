#pragma once

#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "intrinsic/core/image.hpp"
#include "intrinsic/core/termination.hpp"
#include "intrinsic/solver/intrinsic_energy.hpp"
#include "intrinsic/solver/intrinsic_options.hpp"
#include "intrinsic/solver/intrinsic_problem.hpp"
#include "intrinsic/solver/log_layers.hpp"

namespace intrinsic::solver {

struct LevelSummary {
  int width = 0;
  int height = 0;
  int irls_iterations = 0;
  int pcg_iterations = 0;  // local PCG steps per sub-domain, summed over IRLS iterations
  double seconds = 0.0;
  // At this level's grid, after its initialisation and at its end; evaluated only with
  // IntrinsicOptions::trace_energy (zero otherwise).
  EnergyTerms energy_before;
  EnergyTerms energy_after;
};

struct IntrinsicSummary {
  std::vector<LevelSummary> levels;  // coarsest first
  EnergyTerms initial_energy;        // finest grid, at the initialisation (r = i or model, s = i - r)
  EnergyTerms final_energy;          // finest grid, at the solution
  double total_seconds = 0.0;
  double scale_shift = 0.0;          // the c of (r + c, s - c) applied by normalisation
  std::int64_t non_finite_pixels = 0;  // solved input pixels with a NaN or infinite channel, read as black
  // Always kConvergence: the solver runs its fixed schedule of IRLS and PCG iterations (and
  // reads non-finite input pixels as black). Read alike with every other solver's end.
  Termination termination;

  // "5 levels, 7x7 IRLS/PCG, E 1.23e5 -> 4.56e3, 41.2 ms"
  std::string brief() const;
};

struct IntrinsicResult {
  LogLayers log;    // finest level, r and s
  ImageF albedo;    // linear RGB, 3 channels; = input where the pixel is not solved
  ImageF shading;   // linear grey, 1 channel; = 1 where the pixel is not solved
  IntrinsicSummary summary;
};

// Coarse-to-fine IRLS with Schwarz-decomposed PCG for the energy of IntrinsicEnergy (Meka et
// al. 2017, section 6.2). Holds its workspaces, so solving a stream of same-sized frames with
// one solver allocates nothing after the first frame's setup of its coefficient arrays.
class IntrinsicSolver {
 public:
  explicit IntrinsicSolver(IntrinsicOptions options = {});
  ~IntrinsicSolver();
  IntrinsicSolver(IntrinsicSolver&&) noexcept;
  IntrinsicSolver& operator=(IntrinsicSolver&&) noexcept;

  const IntrinsicOptions& options() const { return options_; }

  IntrinsicResult solve(const IntrinsicProblem& problem);
  // The same into `result`, reusing its images' storage (for streams of frames).
  void solve(const IntrinsicProblem& problem, IntrinsicResult& result);

 private:
  struct Workspace;
  IntrinsicOptions options_;
  std::unique_ptr<Workspace> workspace_;
};

// The problem at half resolution: image, mask (box filter, then > 0.5), strokes, model; into
// `out`, reusing its storage.
IntrinsicProblem downsample(const IntrinsicProblem& problem);
void downsample(const IntrinsicProblem& problem, IntrinsicProblem& out);

// One-call convenience: IntrinsicSolver(options).solve(problem).
IntrinsicResult decompose(const IntrinsicProblem& problem, const IntrinsicOptions& options = {});

}  // namespace intrinsic::solver
