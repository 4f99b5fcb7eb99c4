#include "intrinsic/collection/reflectance_ratios.hpp"

#include <algorithm>
#include <cmath>

#include "intrinsic/core/error.hpp"
#include "intrinsic/core/parallel.hpp"
#include "intrinsic/core/statistics.hpp"

namespace intrinsic::collection {

void RatioOptions::validate() const {
  require(max_log_deviation > 0.0, "RatioOptions.max_log_deviation must be > 0");
  require(min_inlier_fraction >= 0.0 && min_inlier_fraction <= 1.0, "RatioOptions.min_inlier_fraction must be in [0, 1]");
  require(min_observations >= 1, "RatioOptions.min_observations must be >= 1");
  require(min_radiance >= 0.0f, "RatioOptions.min_radiance must be >= 0");
}

namespace {

enum class Verdict { kReliable, kTooFew, kSpread };

}  // namespace

RatioResult estimate_reflectance_ratios(const PhotoCollection& collection, std::span<const PointPair> pairs,
                                        std::span<const float> ambient_occlusion, const RatioOptions& options) {
  options.validate();
  require(ambient_occlusion.empty() || ambient_occlusion.size() == collection.points.size(),
          "estimate_reflectance_ratios: ambient_occlusion must be empty or have one value per point");
  const std::size_t n = pairs.size();
  for (const PointPair& pair : pairs)
    require(pair.p >= 0 && pair.q >= 0 && static_cast<std::size_t>(std::max(pair.p, pair.q)) < collection.points.size(),
            "estimate_reflectance_ratios: pair index out of range");

  std::vector<PairRatio> ratios(n);
  std::vector<Verdict> verdicts(n);
  parallel_for(static_cast<std::int64_t>(n), [&](std::int64_t first, std::int64_t last) {
    std::vector<Eigen::Vector3f> logs;
    std::vector<float> channel;
    for (std::int64_t k = first; k < last; ++k) {
      const PointPair& pair = pairs[k];
      const auto& a = collection.observations[pair.p];
      const auto& b = collection.observations[pair.q];
      // The photos that see both (the lists are ascending by photo).
      logs.clear();
      for (std::size_t i = 0, j = 0; i < a.size() && j < b.size();) {
        if (a[i].photo < b[j].photo) { ++i; continue; }
        if (b[j].photo < a[i].photo) { ++j; continue; }
        const CollectionPhoto& photo = collection.photos[a[i].photo];
        const Eigen::Vector3f ip = photo.radiance_at(a[i].pixel);
        const Eigen::Vector3f iq = photo.radiance_at(b[j].pixel);
        if (ip.minCoeff() >= options.min_radiance && iq.minCoeff() >= options.min_radiance)
          logs.push_back((iq.array().log() - ip.array().log()).matrix());
        ++i;
        ++j;
      }
      PairRatio& ratio = ratios[k];
      ratio.p = pair.p;
      ratio.q = pair.q;
      ratio.observations = static_cast<int>(logs.size());
      if (static_cast<int>(logs.size()) < options.min_observations) {
        verdicts[k] = Verdict::kTooFew;
        continue;
      }
      Eigen::Vector3f middle;
      for (int c = 0; c < 3; ++c) {
        channel.clear();
        for (const Eigen::Vector3f& l : logs) channel.push_back(l[c]);
        middle[c] = median_in_place(channel);  // in float, as Matlab's median
      }
      // Eq. 6: an observation is near when every channel is within the threshold.
      std::size_t near = 0;
      for (const Eigen::Vector3f& l : logs)
        if ((l - middle).cwiseAbs().maxCoeff() <= options.max_log_deviation) ++near;
      ratio.inlier_fraction = static_cast<float>(near) / static_cast<float>(logs.size());
      if (ratio.inlier_fraction < options.min_inlier_fraction) {
        verdicts[k] = Verdict::kSpread;
        continue;
      }
      // Eq. 4: I(q)/I(p) = R(q)/R(p) · α(q)/α(p), so the reflectance ratio is the radiance ratio
      // times α(p)/α(q).
      if (!ambient_occlusion.empty())
        middle.array() += std::log(std::max(ambient_occlusion[pair.p], 1e-3f)) -
                          std::log(std::max(ambient_occlusion[pair.q], 1e-3f));
      ratio.log_ratio = middle;
      verdicts[k] = Verdict::kReliable;
    }
  });

  RatioResult result;
  for (std::size_t k = 0; k < n; ++k) {
    switch (verdicts[k]) {
      case Verdict::kReliable: result.reliable.push_back(ratios[k]); break;
      case Verdict::kTooFew: ++result.rejected_too_few; break;
      case Verdict::kSpread: ++result.rejected_spread; break;
    }
  }
  return result;
}

}  // namespace intrinsic::collection
