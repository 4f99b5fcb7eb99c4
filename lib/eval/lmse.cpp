#include "intrinsic/eval/lmse.hpp"

#include <algorithm>
#include <cstdio>
#include <string>

#include "image_pair.hpp"
#include "intrinsic/core/color.hpp"
#include "intrinsic/core/error.hpp"

namespace intrinsic::eval {
namespace {

// Σ_w SSE_w and Σ_w Σ m·t² of channel c over all windows (Grosse et al.'s local_error).
struct LocalError {
  double sse = 0.0;
  double energy = 0.0;
};

LocalError local_error(const detail::ImagePair& pair, int c, const LmseOptions& options) {
  LocalError total;
  const int k = options.window;
  for (int y0 = 0; y0 + k <= pair.height(); y0 += options.shift)
    for (int x0 = 0; x0 + k <= pair.width(); x0 += options.shift) {
      double tx = 0.0, xx = 0.0, tt = 0.0;
      for (int y = y0; y < y0 + k; ++y)
        for (int x = x0; x < x0 + k; ++x) {
          if (!pair.selected(x, y)) continue;
          const double t = pair.truth(x, y, c);
          const double p = pair.prediction(x, y, c);
          tx += t * p;
          xx += p * p;
          tt += t * t;
        }
      const double alpha = xx > options.min_prediction_energy ? tx / xx : 0.0;
      double sse = 0.0;
      for (int y = y0; y < y0 + k; ++y)
        for (int x = x0; x < x0 + k; ++x) {
          if (!pair.selected(x, y)) continue;
          const double d = pair.truth(x, y, c) - alpha * pair.prediction(x, y, c);
          sse += d * d;
        }
      total.sse += sse;
      total.energy += tt;
    }
  return total;
}

std::vector<double> lmse_channels(const char* metric, const ImageF& truth, const ImageF& prediction,
                                  const ImageF& mask, const LmseOptions& options) {
  options.validate();
  const detail::ImagePair pair(metric, truth, prediction, mask);
  require(pair.width() >= options.window && pair.height() >= options.window,
          std::string(metric) + ": the image (" + std::to_string(pair.width()) + "x" +
              std::to_string(pair.height()) + ") is smaller than one " +
              std::to_string(options.window) + " px window");
  std::vector<double> out;
  for (int c = 0; c < pair.channels(); ++c) {
    const LocalError e = local_error(pair, c, options);
    require(e.energy > 0.0, std::string(metric) + ": the truth of channel " + std::to_string(c) +
                                " is zero in every evaluated window");
    out.push_back(e.sse / e.energy);
  }
  return out;
}

}  // namespace

void LmseOptions::validate() const {
  require(window >= 1, "LmseOptions.window must be >= 1, is " + std::to_string(window));
  require(shift >= 1, "LmseOptions.shift must be >= 1, is " + std::to_string(shift));
  require(min_prediction_energy >= 0.0, "LmseOptions.min_prediction_energy must be >= 0");
}

std::vector<double> lmse_per_channel(const ImageF& truth, const ImageF& prediction,
                                     const ImageF& mask, const LmseOptions& options) {
  return lmse_channels("lmse", truth, prediction, mask, options);
}

double lmse_grey(const ImageF& truth, const ImageF& prediction, const ImageF& mask,
                 const LmseOptions& options) {
  return lmse_channels("lmse_grey", channel_mean(truth), channel_mean(prediction), mask, options)
      .front();
}

MitScore mit_score(const ImageF& truth_albedo, const ImageF& truth_shading,
                   const ImageF& predicted_albedo, const ImageF& predicted_shading,
                   const ImageF& mask, const LmseOptions& options) {
  MitScore score;
  score.albedo_lmse = lmse_grey(truth_albedo, predicted_albedo, mask, options);
  score.shading_lmse = lmse_grey(truth_shading, predicted_shading, mask, options);
  score.lmse = 0.5 * score.albedo_lmse + 0.5 * score.shading_lmse;
  score.albedo_lmse_per_channel = lmse_per_channel(truth_albedo, predicted_albedo, mask, options);
  score.shading_lmse_per_channel = lmse_per_channel(truth_shading, predicted_shading, mask, options);
  // Grey shading (one value) pairs with every albedo channel.
  const std::vector<double>& a = score.albedo_lmse_per_channel;
  const std::vector<double>& s = score.shading_lmse_per_channel;
  require(a.size() == s.size() || a.size() == 1 || s.size() == 1,
          "mit_score: albedo has " + std::to_string(a.size()) + " channels but shading has " +
              std::to_string(s.size()));
  const std::size_t channels = std::max(a.size(), s.size());
  double sum = 0.0;
  for (std::size_t c = 0; c < channels; ++c)
    sum += 0.5 * a[a.size() == 1 ? 0 : c] + 0.5 * s[s.size() == 1 ? 0 : c];
  score.lmse_per_channel = sum / static_cast<double>(channels);
  return score;
}

std::string MitScore::brief() const {
  char text[160];
  std::snprintf(text, sizeof text, "LMSE %.5f (albedo %.5f, shading %.5f), per channel %.5f", lmse,
                albedo_lmse, shading_lmse, lmse_per_channel);
  return text;
}

}  // namespace intrinsic::eval
