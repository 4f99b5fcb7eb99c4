#include "intrinsic/eval/mse.hpp"

#include <vector>

#include "image_pair.hpp"
#include "intrinsic/core/error.hpp"

namespace intrinsic::eval {
namespace {

// Per-channel sums over the selected pixels.
struct ChannelSums {
  std::vector<double> truth_prediction;  // Σ t·x
  std::vector<double> prediction_sq;     // Σ x²
};

ChannelSums channel_sums(const detail::ImagePair& pair) {
  ChannelSums sums{std::vector<double>(pair.channels(), 0.0), std::vector<double>(pair.channels(), 0.0)};
  for (int y = 0; y < pair.height(); ++y)
    for (int x = 0; x < pair.width(); ++x) {
      if (!pair.selected(x, y)) continue;
      for (int c = 0; c < pair.channels(); ++c) {
        const double p = pair.prediction(x, y, c);
        sums.truth_prediction[c] += pair.truth(x, y, c) * p;
        sums.prediction_sq[c] += p * p;
      }
    }
  return sums;
}

double least_squares_scale(double truth_prediction, double prediction_sq) {
  return prediction_sq > 0.0 ? truth_prediction / prediction_sq : 0.0;
}

// 1/(N·C) Σ (t − scale_c·x)² over the selected pixels.
double scaled_mse(const char* metric, const detail::ImagePair& pair, const std::vector<double>& scale) {
  const std::size_t n = pair.selected_count();
  require(n > 0, std::string(metric) + ": the mask selects no pixel");
  double sum = 0.0;
  for (int y = 0; y < pair.height(); ++y)
    for (int x = 0; x < pair.width(); ++x) {
      if (!pair.selected(x, y)) continue;
      for (int c = 0; c < pair.channels(); ++c) {
        const double d = pair.truth(x, y, c) - scale[c] * pair.prediction(x, y, c);
        sum += d * d;
      }
    }
  return sum / (static_cast<double>(n) * pair.channels());
}

}  // namespace

double mse(const ImageF& truth, const ImageF& prediction, const ImageF& mask) {
  const detail::ImagePair pair("mse", truth, prediction, mask);
  return scaled_mse("mse", pair, std::vector<double>(pair.channels(), 1.0));
}

double scale_invariant_mse(const ImageF& truth, const ImageF& prediction, const ImageF& mask,
                           ScaleFit fit) {
  const detail::ImagePair pair("scale_invariant_mse", truth, prediction, mask);
  const ChannelSums sums = channel_sums(pair);
  std::vector<double> scale(pair.channels());
  if (fit == ScaleFit::kPerChannel) {
    for (int c = 0; c < pair.channels(); ++c)
      scale[c] = least_squares_scale(sums.truth_prediction[c], sums.prediction_sq[c]);
  } else {
    double tp = 0.0, pp = 0.0;
    for (int c = 0; c < pair.channels(); ++c) {
      tp += sums.truth_prediction[c];
      pp += sums.prediction_sq[c];
    }
    scale.assign(pair.channels(), least_squares_scale(tp, pp));
  }
  return scaled_mse("scale_invariant_mse", pair, scale);
}

}  // namespace intrinsic::eval
