#include "intrinsic/collection/point_resampling.hpp"

#include <algorithm>
#include <numeric>

#include "intrinsic/core/error.hpp"

namespace intrinsic::collection {

void ResamplingOptions::validate() const {
  require(max_points >= 1, "ResamplingOptions.max_points must be >= 1");
  require(max_edge_variance > 0.0, "ResamplingOptions.max_edge_variance must be > 0");
}

namespace {

// Variance over the 3x3 neighbourhood (clipped at the border), averaged over channels.
double local_variance(const ImageF& image, int pixel) {
  const int x0 = pixel % image.width();
  const int y0 = pixel / image.width();
  double total = 0.0;
  for (int c = 0; c < 3; ++c) {
    double sum = 0.0, sum2 = 0.0;
    int n = 0;
    for (int y = std::max(0, y0 - 1); y <= std::min(image.height() - 1, y0 + 1); ++y)
      for (int x = std::max(0, x0 - 1); x <= std::min(image.width() - 1, x0 + 1); ++x) {
        const double v = image(x, y, c);
        sum += v;
        sum2 += v * v;
        ++n;
      }
    const double mean = sum / n;
    total += std::max(0.0, sum2 / n - mean * mean);
  }
  return total / 3.0;
}

}  // namespace

ResamplingResult resample_points(const PhotoCollection& collection, const ResamplingOptions& options) {
  options.validate();
  const std::vector<int> slot = decomposed_slots(collection);
  const std::size_t decomposed = collection.decomposed.size();

  // Per decomposed photo, per pixel: the points landing there (CSR) and whether one is selected.
  std::vector<std::vector<int>> start(decomposed), landing(decomposed);
  std::vector<std::vector<char>> covered(decomposed);
  for (std::size_t d = 0; d < decomposed; ++d) {
    const std::size_t pixels = collection.photos[collection.decomposed[d]].radiance.pixel_count();
    start[d].assign(pixels + 1, 0);
    covered[d].assign(pixels, 0);
  }
  for (const auto& list : collection.observations)
    for (const PointObservation& o : list)
      if (slot[o.photo] >= 0) ++start[slot[o.photo]][o.pixel + 1];
  for (std::size_t d = 0; d < decomposed; ++d) {
    std::partial_sum(start[d].begin(), start[d].end(), start[d].begin());
    landing[d].resize(start[d].back());
  }
  {
    std::vector<std::vector<int>> fill(decomposed);
    for (std::size_t d = 0; d < decomposed; ++d) fill[d].assign(start[d].begin(), start[d].end() - 1);
    for (std::size_t i = 0; i < collection.observations.size(); ++i)
      for (const PointObservation& o : collection.observations[i])
        if (slot[o.photo] >= 0) landing[slot[o.photo]][fill[slot[o.photo]][o.pixel]++] = static_cast<int>(i);
  }

  const auto all_free = [&](int point) {
    for (const PointObservation& o : collection.observations[point])
      if (slot[o.photo] >= 0 && covered[slot[o.photo]][o.pixel]) return false;
    return true;
  };
  std::vector<int> selected;
  for (std::size_t d = 0; d < decomposed; ++d)
    for (std::size_t pixel = 0; pixel + 1 < start[d].size(); ++pixel) {
      if (covered[d][pixel]) continue;
      int best = -1;
      for (int k = start[d][pixel]; k < start[d][pixel + 1]; ++k) {
        const int point = landing[d][k];
        if (best >= 0 && collection.observations[point].size() <= collection.observations[best].size()) continue;
        if (all_free(point)) best = point;
      }
      if (best < 0) continue;
      selected.push_back(best);
      for (const PointObservation& o : collection.observations[best])
        if (slot[o.photo] >= 0) covered[slot[o.photo]][o.pixel] = 1;
    }

  ResamplingResult result;
  std::vector<int> kept;
  for (const int point : selected) {
    std::vector<double> variances;
    for (const PointObservation& o : collection.observations[point])
      if (slot[o.photo] >= 0) variances.push_back(local_variance(collection.photos[o.photo].radiance, o.pixel));
    std::nth_element(variances.begin(), variances.begin() + variances.size() / 2, variances.end());
    if (variances[variances.size() / 2] > options.max_edge_variance) ++result.dropped_on_edges;
    else kept.push_back(point);
  }
  if (kept.size() > options.max_points) {
    std::stable_sort(kept.begin(), kept.end(), [&](int a, int b) {
      return collection.observations[a].size() > collection.observations[b].size();
    });
    result.dropped_over_limit = kept.size() - options.max_points;
    kept.resize(options.max_points);
  }
  std::sort(kept.begin(), kept.end());
  result.selected = std::move(kept);
  return result;
}

}  // namespace intrinsic::collection
