#pragma once

#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include "intrinsic/core/image.hpp"

namespace intrinsic::eval {

// Human reflectance judgements of the Intrinsic Images in the Wild dataset (Bell, Bala and
// Snavely, "Intrinsic Images in the Wild", SIGGRAPH 2014), one JSON file per photo:
//   {"intrinsic_points": [{"id": 3, "x": 0.41, "y": 0.72, "opaque": true, ...}, ...],
//    "intrinsic_comparisons": [{"point1": 3, "point2": 8, "darker": "1" | "2" | "E" | null,
//                               "darker_score": 0.87 | null, ...}, ...]}
// x and y are normalised image coordinates in [0, 1] (x to the right, y down); other keys are
// ignored.
struct JudgementPoint {
  long long id = 0;
  double x = 0.0;
  double y = 0.0;
  bool opaque = false;
};

// Which point the humans judged to have the darker reflectance.
enum class Darker { kFirst, kSecond, kEqual };

struct JudgementComparison {
  std::size_t point1 = 0;  // indices into Judgements::points
  std::size_t point2 = 0;
  std::optional<Darker> darker;  // null in the file: no consensus
  std::optional<double> weight;  // "darker_score", the confidence w_i; null when absent
};

struct Judgements {
  std::vector<JudgementPoint> points;
  std::vector<JudgementComparison> comparisons;
};

// Parses a judgement file. Throws IoError when it cannot be read and ParseError naming the file
// (and the line for JSON syntax errors, the entry index such as "intrinsic_comparisons[4]" for
// bad content) when a key is missing or has the wrong type, "darker" is not "1", "2", "E" or
// null, x or y lie outside [0, 1], a point id repeats, or a comparison names an unknown point.
Judgements read_judgements(const std::filesystem::path& path);
// The same on text in memory; `source` names it in errors.
Judgements parse_judgements(const std::string& text, const std::string& source);

struct WhdrOptions {
  // The ratio threshold where humans switch from "about the same" to "one is darker"
  // (Bell et al. 2014, Sec. 3.5: δ = 10 %).
  double delta = 0.10;
  // Grey reflectance values are clamped below by this before ratios are taken (as in the
  // dataset's whdr.py).
  double min_reflectance = 1e-10;

  void validate() const;
};

// Weighted human disagreement rate (Bell et al. 2014, Sec. 3.5, Eq. 9), following the
// dataset's reference whdr.py:
// - a comparison counts when "darker" is given, its weight w_i is given and > 0, and both
//   points are opaque; the others are skipped;
// - the reflectance at a point is sampled at the pixel (floor(x·width), floor(y·height)),
//   clamped to the image (x = 1 lands on the last column), and reduced to grey by the mean of
//   its channels, clamped below by min_reflectance;
// - the algorithm's judgement is "1" when R2/R1 > 1 + δ, "2" when R1/R2 > 1 + δ, else "E";
// - WHDR = Σ_i w_i·[human_i ≠ algorithm_i] / Σ_i w_i over the counted comparisons.
// The reflectance is linear (this library's albedo layer).
struct WhdrResult {
  std::optional<double> whdr;          // none when no comparison counts
  std::optional<double> whdr_equal;    // over the counted comparisons humans judged "E"
  std::optional<double> whdr_inequal;  // over those judged "1" or "2"
  std::size_t comparisons_counted = 0;
  std::size_t comparisons_skipped = 0;
  double weight_sum = 0.0;

  std::string brief() const;
};

WhdrResult whdr(const ImageF& reflectance, const Judgements& judgements,
                const WhdrOptions& options = {});

}  // namespace intrinsic::eval
