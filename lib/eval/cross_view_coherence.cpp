#include "intrinsic/eval/cross_view_coherence.hpp"

#include <cmath>
#include <cstdio>
#include <map>

#include "bilinear.hpp"
#include "log_offsets.hpp"
#include "intrinsic/core/error.hpp"

namespace intrinsic::eval {
namespace {

bool inside(const ImageF& image, const Eigen::Vector2f& pixel) {
  return pixel.x() > -0.5f && pixel.y() > -0.5f && pixel.x() < image.width() - 0.5f &&
         pixel.y() < image.height() - 0.5f;
}

// mean_c of the population standard deviation over the members of values[k·channels + c]
// after adding offsets[members[k]].
float spread(std::span<const int> members, const std::vector<float>& values, int channels,
             const std::vector<double>& offsets) {
  const auto n = static_cast<double>(members.size());
  double sum = 0.0;
  for (int c = 0; c < channels; ++c) {
    double mean = 0.0;
    for (std::size_t k = 0; k < members.size(); ++k) mean += values[k * channels + c] + offsets[members[k]];
    mean /= n;
    double variance = 0.0;
    for (std::size_t k = 0; k < members.size(); ++k) {
      const double d = values[k * channels + c] + offsets[members[k]] - mean;
      variance += d * d;
    }
    sum += std::sqrt(variance / n);
  }
  return static_cast<float>(sum / channels);
}

}  // namespace

void CrossViewCoherenceOptions::validate() const {
  require(min_observations >= 2,
          "CrossViewCoherenceOptions.min_observations must be >= 2, is " + std::to_string(min_observations));
  require(tolerance >= 0.0 && std::isfinite(tolerance), "CrossViewCoherenceOptions.tolerance must be >= 0");
}

CrossViewCoherence cross_view_coherence(std::span<const ImageF> albedos, std::span<const PointTrack> tracks,
                                        const CrossViewCoherenceOptions& options) {
  options.validate();
  const int channels = albedos.empty() ? 1 : albedos[0].channels();
  for (std::size_t k = 0; k < albedos.size(); ++k)
    require(!albedos[k].empty() && albedos[k].channels() == channels && (channels == 1 || channels == 3),
            "cross_view_coherence: albedos[" + std::to_string(k) + "] has " +
                std::to_string(albedos[k].channels()) + " channels; all photos need the same, 1 or 3");

  // The log albedo of every observation of every used track, in track order.
  std::vector<std::vector<int>> members;
  std::vector<std::vector<float>> values;
  CrossViewCoherence result;
  for (std::size_t t = 0; t < tracks.size(); ++t) {
    const std::vector<TrackObservation>& observations = tracks[t].observations;
    if (static_cast<int>(observations.size()) < options.min_observations) {
      ++result.tracks_skipped;
      continue;
    }
    std::vector<int> track_members;
    std::vector<float> track_values;
    for (std::size_t o = 0; o < observations.size(); ++o) {
      const TrackObservation& obs = observations[o];
      const std::string where = "cross_view_coherence: tracks[" + std::to_string(t) + "].observations[" +
                                std::to_string(o) + "]: ";
      require(obs.photo >= 0 && static_cast<std::size_t>(obs.photo) < albedos.size(),
              where + "photo " + std::to_string(obs.photo) + " is not one of the " +
                  std::to_string(albedos.size()) + " photos");
      const ImageF& albedo = albedos[obs.photo];
      require(inside(albedo, obs.pixel), where + "pixel (" + std::to_string(obs.pixel.x()) + ", " +
                                             std::to_string(obs.pixel.y()) + ") lies outside photo " +
                                             std::to_string(obs.photo) + " (" + std::to_string(albedo.width()) +
                                             "x" + std::to_string(albedo.height()) + ")");
      const detail::BilinearTaps taps(obs.pixel.x(), obs.pixel.y(), albedo.width(), albedo.height());
      track_members.push_back(obs.photo);
      for (int c = 0; c < channels; ++c) track_values.push_back(taps.sample_log(albedo, c));
    }
    members.push_back(std::move(track_members));
    values.push_back(std::move(track_values));
  }
  result.tracks_used = members.size();

  detail::LogOffsetProblem problem(static_cast<int>(albedos.size()));
  for (std::size_t t = 0; t < members.size(); ++t) problem.add_group(members[t], values[t], channels);
  result.photo_log_offsets = problem.solve();

  const std::vector<double> no_offsets(albedos.size(), 0.0);
  std::vector<float> raw, aligned;
  for (std::size_t t = 0; t < members.size(); ++t) {
    raw.push_back(spread(members[t], values[t], channels, no_offsets));
    aligned.push_back(spread(members[t], values[t], channels, result.photo_log_offsets));
  }
  result.raw = summarize(raw, options.tolerance);
  result.scale_aligned = summarize(aligned, options.tolerance);
  return result;
}

std::string CrossViewCoherence::brief() const {
  char text[256];
  std::snprintf(text, sizeof text,
                "%zu tracks (%zu skipped): mean log albedo spread %.4f (scale-aligned %.4f), median %.4f "
                "(%.4f), within tolerance %.1f %% (%.1f %%)",
                tracks_used, tracks_skipped, raw.mean, scale_aligned.mean, raw.median, scale_aligned.median,
                100.0 * raw.fraction_within, 100.0 * scale_aligned.fraction_within);
  return text;
}

std::vector<PointTrack> tracks_from_colmap(const io::ColmapModel& model, std::span<const std::uint32_t> image_ids) {
  std::map<std::uint32_t, int> photo_of_image;
  for (std::size_t k = 0; k < image_ids.size(); ++k) photo_of_image[image_ids[k]] = static_cast<int>(k);
  std::vector<PointTrack> tracks;
  for (const auto& [id, point] : model.points) {
    PointTrack track;
    for (const io::ColmapTrackElement& element : point.track) {
      const auto photo = photo_of_image.find(element.image_id);
      if (photo == photo_of_image.end()) continue;
      const auto image = model.images.find(element.image_id);
      require(image != model.images.end() && element.point2d_index < image->second.points2d.size(),
              "tracks_from_colmap: point " + std::to_string(id) + " names image " +
                  std::to_string(element.image_id) + ", 2D point " + std::to_string(element.point2d_index) +
                  ", which the model does not have");
      const Eigen::Vector2d xy = image->second.points2d[element.point2d_index].xy;
      track.observations.push_back(
          {photo->second, (xy - Eigen::Vector2d::Constant(io::kColmapPixelOffset)).cast<float>()});
    }
    tracks.push_back(std::move(track));
  }
  return tracks;
}

}  // namespace intrinsic::eval
