#include "intrinsic/video/intrinsic_video.hpp"
#include "intrinsic/video/offline.hpp"

#include <cmath>
#include <cstdio>
#include <map>
#include <optional>
#include <utility>
#include <vector>

#include <gtest/gtest.h>

#include "intrinsic/synth/presets.hpp"
#include "intrinsic/synth/render.hpp"

namespace intrinsic::video {
namespace {

// Frames of the synthetic room with exact ground truth, rendered once for the whole file.
struct RoomFrames {
  PinholeCamera camera = synth::room_camera(160, 120);
  std::vector<Rigid3f> poses;
  std::vector<synth::RenderedFrame> frames;
};

const RoomFrames& room_frames() {
  static const RoomFrames room = [] {
    RoomFrames r;
    const synth::Scene scene = synth::room_scene();
    const synth::Lighting lighting = synth::room_lighting();
    for (const Rigid3d& pose : synth::room_trajectory(10)) {
      r.poses.push_back(pose.cast<float>());
      r.frames.push_back(synth::render(scene, lighting, r.camera, pose));
    }
    return r;
  }();
  return room;
}

VideoOptions small_options() {
  VideoOptions options;
  options.solver.levels = 4;
  return options;
}

// The mean log-albedo (over channels and pixels) of the largest region of one material whose
// ground-truth albedo is uniform, per frame.
std::vector<double> uniform_region_log_albedo(const std::vector<ImageF>& albedos, const RoomFrames& room) {
  // The material with most pixels in frame 0 whose ground-truth albedo is the same everywhere.
  std::map<int, std::pair<Eigen::Vector3f, int>> seen;
  std::map<int, bool> uniform;
  const synth::RenderedFrame& first = room.frames.front();
  for (std::size_t k = 0; k < first.material_id.pixel_count(); ++k) {
    const int m = first.material_id.data()[k];
    if (m == 0) continue;
    const Eigen::Vector3f a(first.albedo.data() + 3 * k);
    auto [it, inserted] = seen.try_emplace(m, a, 0);
    it->second.second++;
    if (inserted) uniform[m] = true;
    if ((a - it->second.first).norm() > 1e-4f) uniform[m] = false;
  }
  int best = -1, best_count = 0;
  for (const auto& [m, entry] : seen)
    if (uniform[m] && entry.second > best_count) best = m, best_count = entry.second;
  EXPECT_GT(best_count, 500) << "no large uniform surface in view";
  std::vector<double> means;
  for (std::size_t f = 0; f < albedos.size(); ++f) {
    double sum = 0.0;
    int count = 0;
    const synth::RenderedFrame& truth = room.frames[f];
    for (std::size_t k = 0; k < truth.material_id.pixel_count(); ++k) {
      if (truth.material_id.data()[k] != best) continue;
      for (int c = 0; c < 3; ++c) sum += std::log(std::max(1e-4f, albedos[f].data()[3 * k + c]));
      count += 3;
    }
    means.push_back(sum / count);
  }
  return means;
}

double standard_deviation(const std::vector<double>& values) {
  double mean = 0.0, sq = 0.0;
  for (const double v : values) mean += v;
  mean /= static_cast<double>(values.size());
  for (const double v : values) sq += (v - mean) * (v - mean);
  return std::sqrt(sq / static_cast<double>(values.size()));
}

std::vector<ImageF> run(const VideoOptions& options, const RoomFrames& room) {
  IntrinsicVideo video(room.camera, options, room.poses.front());
  std::vector<ImageF> albedos;
  for (std::size_t f = 0; f < room.frames.size(); ++f) {
    const FrameResult result = video.add_frame(room.frames[f].image, room.frames[f].depth, room.poses[f]);
    EXPECT_TRUE(result.integrated) << result.brief();
    EXPECT_EQ(result.warm, options.fusion && f > 0) << result.brief();
    albedos.push_back(result.decomposition.albedo);
  }
  return albedos;
}

TEST(IntrinsicVideo, FusedAlbedoOfAUniformSurfaceVariesLessThanPerFrameEstimates) {
  const RoomFrames& room = room_frames();
  VideoOptions fused = small_options();
  VideoOptions alone = fused;
  alone.fusion = false;
  const double fused_spread = standard_deviation(uniform_region_log_albedo(run(fused, room), room));
  const double alone_spread = standard_deviation(uniform_region_log_albedo(run(alone, room), room));
  EXPECT_LT(fused_spread, 0.5 * alone_spread) << "fused " << fused_spread << ", per frame " << alone_spread;
  std::printf("log-albedo spread over frames: fused %.4f, per frame %.4f\n", fused_spread, alone_spread);
}

TEST(IntrinsicVideo, TracksAsTheReconstructionDoes) {
  // The attribute channels and the decomposition leave the geometry alone: the video's poses are
  // the reconstruction's, bit for bit, and near the ground truth.
  const RoomFrames& room = room_frames();
  IntrinsicVideo video(room.camera, small_options(), room.poses.front());
  tracking::Reconstruction reconstruction(room.camera, small_options().reconstruction, room.poses.front());
  for (std::size_t f = 0; f < 4; ++f) {
    const FrameResult result = video.add_frame(room.frames[f].image, room.frames[f].depth);
    const tracking::FrameResult reference = reconstruction.add_frame(room.frames[f].depth);
    EXPECT_EQ(result.tracked, f > 0);
    ASSERT_FALSE(result.lost()) << result.brief();
    EXPECT_EQ(result.world_from_camera.matrix(), reference.world_from_camera.matrix()) << f;
    EXPECT_LT((result.world_from_camera.translation() - room.poses[f].translation()).norm(), 0.01) << f;
    EXPECT_EQ(result.foreground.empty(), f == 0);
    EXPECT_GT(result.seconds.total, 0.0);
  }
}

// The pixels of a frame whose ground-truth surface point lies within `radius` of `centre`.
ImageU8 ball_region(const synth::RenderedFrame& frame, const PinholeCamera& camera, const Rigid3f& world_from_camera,
                    const Eigen::Vector3f& centre, float radius) {
  ImageU8 region(camera.width, camera.height, 1, 0);
  for (int y = 0; y < camera.height; ++y)
    for (int x = 0; x < camera.width; ++x) {
      const float z = frame.depth(x, y);
      if (z <= 0.0f) continue;
      const Eigen::Vector3f world = world_from_camera * camera.unproject(static_cast<float>(x), static_cast<float>(y), z);
      region(x, y) = (world - centre).norm() < radius;
    }
  return region;
}

double iou(const ImageU8& a, const ImageU8& b) {
  std::size_t both = 0, either = 0;
  for (std::size_t k = 0; k < a.pixel_count(); ++k) {
    both += a.data()[k] && b.data()[k];
    either += a.data()[k] || b.data()[k];
  }
  return either == 0 ? 0.0 : static_cast<double>(both) / static_cast<double>(either);
}

TEST(IntrinsicVideo, StrokeDrawnOnOneViewReachesAViewThirtyDegreesAway) {
  // Two views of the table top 40 degrees apart around it, and views between them so that the
  // model is complete where both look.
  const synth::Scene scene = synth::room_scene();
  const synth::Lighting lighting = synth::room_lighting();
  const PinholeCamera camera = synth::room_camera(160, 120);
  const Eigen::Vector3d target(0.0, 0.0, 0.75);
  std::vector<Rigid3d> poses;
  const double kPi = 3.14159265358979;
  for (int k = 0; k <= 4; ++k) {
    const double angle = (-110.0 + 10.0 * k) * kPi / 180.0;
    poses.push_back(synth::look_at(target + Eigen::Vector3d(1.6 * std::cos(angle), 1.6 * std::sin(angle), 0.7), target));
  }
  VideoOptions options = small_options();
  IntrinsicVideo video(camera, options, poses.front().cast<float>());
  std::vector<synth::RenderedFrame> frames;
  for (const Rigid3d& pose : poses) {
    frames.push_back(synth::render(scene, lighting, camera, pose));
    video.add_frame(frames.back().image, frames.back().depth, pose.cast<float>());
  }
  const double angle = rotation_angle(poses.front().inverse() * poses.back());
  ASSERT_GE(angle, 30.0 * kPi / 180.0);

  // A dot stroke at the image centre of the first view.
  io::Stroke stroke;
  stroke.type = io::StrokeType::kConstantShading;
  stroke.radius_px = 8.0f;
  const Eigen::Vector2f centre(79.5f, 59.5f);
  stroke.points = {centre};
  const StrokeResult placed = video.add_stroke(stroke, poses.front().cast<float>());
  EXPECT_EQ(placed.id, 1);
  EXPECT_GT(placed.brush.voxels, 0) << placed.brief();
  video.freeze_geometry();

  const float z = frames.front().depth(80, 60);
  ASSERT_GT(z, 0.0f);
  const Eigen::Vector3f point = poses.front().cast<float>() * camera.unproject(centre, z);
  const float radius = stroke.radius_px * z / camera.fx;
  const FrameResult last = video.add_frame(frames.back().image, frames.back().depth, poses.back().cast<float>());
  ASSERT_EQ(last.strokes.constraints.size(), 1u);
  ImageU8 seen(camera.width, camera.height, 1, 0);
  for (std::size_t k = 0; k < seen.pixel_count(); ++k) seen.data()[k] = last.strokes.id.data()[k] == 1;
  const ImageU8 truth = ball_region(frames.back(), camera, poses.back().cast<float>(), point, radius);
  EXPECT_GE(iou(seen, truth), 0.8);
}

TEST(IntrinsicVideo, StrokeAddedBetweenFramesTakesEffectOnTheNextFrame) {
  const RoomFrames& room = room_frames();
  IntrinsicVideo video(room.camera, small_options(), room.poses.front());
  const FrameResult first = video.add_frame(room.frames[0].image, room.frames[0].depth, room.poses[0]);
  EXPECT_TRUE(first.strokes.empty());
  io::Stroke stroke;
  stroke.type = io::StrokeType::kConstantReflectance;
  stroke.radius_px = 6.0f;
  stroke.points = {{60.0f, 70.0f}, {100.0f, 70.0f}};
  video.add_stroke(stroke, room.poses[0]);
  const FrameResult next = video.add_frame(room.frames[1].image, room.frames[1].depth, room.poses[1]);
  ASSERT_EQ(next.strokes.constraints.size(), 1u);
  EXPECT_EQ(next.strokes.constraints[0].type, io::StrokeType::kConstantReflectance);
  EXPECT_GT(next.strokes.pixel_counts()[0], 100u);
}

TEST(IntrinsicVideo, StrokeTablePastItsCapacityFailsClearlyAndChangesNothing) {
  const RoomFrames& room = room_frames();
  IntrinsicVideo video(room.camera, small_options(), room.poses.front());
  video.add_frame(room.frames[0].image, room.frames[0].depth, room.poses[0]);
  io::Stroke stroke;
  stroke.radius_px = 1.0f;
  for (std::size_t k = 0; k < strokes::kMaxStrokes; ++k) {
    stroke.points = {{static_cast<float>(5 + (k % 15) * 10), static_cast<float>(5 + (k / 15) * 6)}};
    EXPECT_EQ(video.add_stroke(stroke, room.poses[0]).id, k + 1);
  }
  const volume::ConstVoxelArrays arrays = video.volume().arrays();
  const std::vector<std::uint8_t> before(arrays.stroke_id, arrays.stroke_id + arrays.count);
  stroke.points = {{80.0f, 60.0f}};
  try {
    video.add_stroke(stroke, room.poses[0]);
    FAIL() << "the 256th stroke was accepted";
  } catch (const InvalidArgument& error) {
    EXPECT_NE(std::string(error.what()).find("full"), std::string::npos) << error.what();
  }
  EXPECT_EQ(video.stroke_table().size(), strokes::kMaxStrokes);
  const std::vector<std::uint8_t> after(arrays.stroke_id, arrays.stroke_id + arrays.count);
  EXPECT_EQ(before, after);
}

TEST(IntrinsicVideo, FrozenGeometryFusesReflectanceOnly) {
  const RoomFrames& room = room_frames();
  IntrinsicVideo video(room.camera, small_options(), room.poses.front());
  video.add_frame(room.frames[0].image, room.frames[0].depth, room.poses[0]);
  video.freeze_geometry();
  const std::int64_t blocks = video.volume().block_count();
  std::vector<int> weights;
  for (std::int64_t v = 0; v < video.volume().voxel_count(); ++v) weights.push_back(video.volume().weight(v));
  const FrameResult second = video.add_frame(room.frames[5].image, room.frames[5].depth, room.poses[5]);
  EXPECT_GT(second.fused_pixels, 0);
  EXPECT_EQ(video.volume().block_count(), blocks);
  for (std::int64_t v = 0; v < video.volume().voxel_count(); ++v)
    ASSERT_EQ(video.volume().weight(v), weights[static_cast<std::size_t>(v)]);
}

TEST(DecomposeSequence, AFrameTheLoaderSkipsIsLeftOutOfBothPasses) {
  const RoomFrames& room = room_frames();
  IntrinsicVideo video(room.camera, small_options(), room.poses.front());
  std::vector<std::size_t> reads;
  std::vector<std::pair<int, std::size_t>> done;
  const FrameLoader load = [&](std::size_t i) -> std::optional<RgbdInput> {
    reads.push_back(i);
    if (i == 1) return std::nullopt;
    return RgbdInput{room.frames[i].image, room.frames[i].depth, room.poses[i]};
  };
  SequenceCallbacks callbacks;
  callbacks.frame_done = [&](int pass, std::size_t i, const RgbdInput&, const FrameResult&) { done.emplace_back(pass, i); };
  const SequenceResult result = decompose_sequence(video, 3, load, {}, callbacks);
  ASSERT_EQ(result.poses.size(), 3u);
  EXPECT_FALSE(result.poses[1].has_value());
  EXPECT_TRUE(result.poses[2].has_value());
  const std::vector<std::pair<int, std::size_t>> expected = {{1, 0}, {1, 2}, {2, 0}, {2, 2}};
  EXPECT_EQ(done, expected);
  EXPECT_EQ(reads, (std::vector<std::size_t>{0, 1, 2, 0, 2}));  // frame 1 is not read again in pass 2

  // A stroke drawn on the skipped frame cannot be placed.
  io::Stroke stroke;
  stroke.type = io::StrokeType::kConstantShading;
  stroke.frame = 1;
  stroke.points = {{80.0f, 60.0f}};
  IntrinsicVideo again(room.camera, small_options(), room.poses.front());
  EXPECT_THROW(decompose_sequence(again, 3, load, {stroke}), InvalidArgument);
}

TEST(IntrinsicVideo, RejectsFramesOfTheWrongSize) {
  const RoomFrames& room = room_frames();
  IntrinsicVideo video(room.camera, small_options(), room.poses.front());
  EXPECT_THROW(video.add_frame(ImageF(10, 10, 3), room.frames[0].depth), InvalidArgument);
  EXPECT_THROW(video.add_frame(room.frames[0].image, ImageF(10, 10, 1)), InvalidArgument);
}

TEST(VideoOptions, ValidateNamesTheBadField) {
  VideoOptions options;
  options.full_confidence_weight = 0.5f;
  try {
    options.validate();
    FAIL();
  } catch (const InvalidArgument& error) {
    EXPECT_NE(std::string(error.what()).find("full_confidence_weight"), std::string::npos);
  }
}

}  // namespace
}  // namespace intrinsic::video
