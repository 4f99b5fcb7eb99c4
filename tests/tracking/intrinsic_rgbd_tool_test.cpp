// End-to-end runs of intrinsic-rgbd (the intrinsic video, and --reconstruct-only) on a TUM-layout
// sequence the test renders.
#include <gtest/gtest.h>

#include <cstdio>

#include <nlohmann/json.hpp>

#include "intrinsic/io/image_io.hpp"
#include "intrinsic/io/layers.hpp"
#include "intrinsic/io/ply.hpp"
#include "intrinsic/io/rgbd_sequence.hpp"
#include "room_scene.hpp"
#include "support/test_support.hpp"

namespace intrinsic::tracking {
namespace {

using nlohmann::json;

// The pan of the reconstruction test: 1 cm and 0.6 degrees a frame.
Rigid3f trajectory(int k) {
  const float s = static_cast<float>(k);
  return test_scene::first_pose() *
         rigid_from_rotation_vector({0.002 * s, 0.01 * s, 0.003 * s}, {0.008 * s, -0.003 * s, 0.005 * s}).cast<float>();
}

class IntrinsicRgbdTool : public ::testing::Test {
 protected:
  static constexpr int kFrames = 4;

  // One sequence for all tests.
  static void SetUpTestSuite() {
    sequence_ = new test::TempDir;
    const test::AnalyticScene scene = test_scene::room();
    const PinholeCamera camera = test::small_camera();
    std::string rgb = "# colour\n", depth = "# depth\n";
    std::vector<TumPose> truth;
    for (int k = 0; k < kFrames; ++k) {
      char stamp[32];
      std::snprintf(stamp, sizeof stamp, "%.6f", 100.0 + k / 30.0);
      io::write_png(*sequence_ / "rgb" / (std::string(stamp) + ".png"), ImageF(camera.width, camera.height, 3, 0.5f));
      io::write_depth_png(*sequence_ / "depth" / (std::string(stamp) + ".png"), scene.render_depth(camera, trajectory(k)),
                          5000.0);
      rgb += std::string(stamp) + " rgb/" + stamp + ".png\n";
      depth += std::string(stamp) + " depth/" + stamp + ".png\n";
      truth.push_back(to_tum(100.0 + k / 30.0, trajectory(k).cast<double>()));
    }
    test::write_text(*sequence_ / "rgb.txt", rgb);
    test::write_text(*sequence_ / "depth.txt", depth);
    io::write_tum_trajectory(*sequence_ / "groundtruth.txt", truth);
    io::write_camera_json(*sequence_ / "camera.json", camera, 5000.0);
  }
  static void TearDownTestSuite() { delete sequence_; }

  test::ToolRun run(const std::string& arguments) const {
    // Surfaces up to 2.5 m keep the runs short.
    return test::run_tool(INTRINSIC_RGBD_TOOL, sequence_->path().string() + " --depth-max 2.5 " + arguments, output_);
  }

  static test::TempDir* sequence_;
  test::TempDir output_;
};

test::TempDir* IntrinsicRgbdTool::sequence_ = nullptr;

TEST_F(IntrinsicRgbdTool, TracksFusesAndWritesTheOutputs) {
  const test::ToolRun result = run("-o " + (output_ / "out").string() + " --reconstruct-only --threads 2");
  ASSERT_EQ(result.status, 0) << result.err;
  // The trajectory follows the ground truth (the first frame is placed at its pose).
  const std::vector<TumPose> poses = io::read_tum_trajectory(output_ / "out" / "trajectory.txt");
  ASSERT_EQ(poses.size(), static_cast<std::size_t>(kFrames));
  for (int k = 0; k < kFrames; ++k) {
    EXPECT_NEAR(poses[static_cast<std::size_t>(k)].timestamp, 100.0 + k / 30.0, 1e-6);
    const Rigid3d error = trajectory(k).cast<double>().inverse() * to_rigid(poses[static_cast<std::size_t>(k)]);
    EXPECT_LT(translation_norm(error), 1e-3) << "frame " << k;
  }
  // The mesh lies on the room's surfaces.
  const io::PlyMesh mesh = io::read_ply(output_ / "out" / "mesh.ply");
  ASSERT_GT(mesh.faces.size(), 10000u);
  const test::AnalyticScene scene = test_scene::room();
  std::size_t near = 0;
  for (const Eigen::Vector3f& p : mesh.positions) near += scene.distance(p) < 0.005f;
  EXPECT_GT(static_cast<double>(near), 0.99 * static_cast<double>(mesh.positions.size()));
  const json report = json::parse(test::read_text(output_ / "out" / "report.json"));
  EXPECT_EQ(report["frames"], kFrames);
  EXPECT_EQ(report["tracking_failures"], 0);
  EXPECT_EQ(report["bytes_per_voxel"], 3);
  EXPECT_GT(report["blocks"].get<int>(), 0);
  EXPECT_EQ(report["voxels"].get<int>(), 512 * report["blocks"].get<int>());
  for (const char* stage : {"integrate", "raycast", "icp"}) EXPECT_GT(report["median_ms"][stage].get<double>(), 0.0);
  EXPECT_EQ(report["per_frame"].size(), static_cast<std::size_t>(kFrames));
  EXPECT_EQ(report["mesh"]["triangles"], mesh.faces.size());
}

TEST_F(IntrinsicRgbdTool, GroundTruthPosesAndFrameRange) {
  const test::ToolRun result = run("-o " + (output_ / "gt").string() + " --reconstruct-only --poses groundtruth --frames 1:3");
  ASSERT_EQ(result.status, 0) << result.err;
  const std::vector<TumPose> poses = io::read_tum_trajectory(output_ / "gt" / "trajectory.txt");
  ASSERT_EQ(poses.size(), 2u);
  EXPECT_TRUE(to_rigid(poses[0]).isApprox(trajectory(1).cast<double>(), 1e-6));
  const json report = json::parse(test::read_text(output_ / "gt" / "report.json"));
  EXPECT_EQ(report["poses"], "groundtruth");
  EXPECT_EQ(report["median_ms"]["icp"], 0.0);
}

TEST_F(IntrinsicRgbdTool, WarnsWhenTheVolumeIsFull) {
  const test::ToolRun result = run("-o " + (output_ / "full").string() + " --reconstruct-only --max-blocks 20 --frames 0:2");
  ASSERT_EQ(result.status, 0) << result.err;
  EXPECT_NE(result.err.find("warning: the volume is full"), std::string::npos) << result.err;
  const json report = json::parse(test::read_text(output_ / "full" / "report.json"));
  EXPECT_EQ(report["capacity_reached"], true);
  EXPECT_EQ(report["blocks"], 20);
  EXPECT_GT(report["dropped_blocks"].get<int>(), 0);
}

TEST_F(IntrinsicRgbdTool, MemoryBoundCapsTheVolume) {
  // Geometry only: a block costs 512 voxels x 3 bytes + 16 bytes of coordinates and stamp + at
  // most 4 hash slots of 16 bytes = 1616 bytes, so 32.5 kB hold 20 blocks.
  const test::ToolRun result = run("-o " + (output_ / "mb").string() + " --reconstruct-only --max-memory 0.0325 --frames 0:2");
  ASSERT_EQ(result.status, 0) << result.err;
  EXPECT_NE(result.err.find("warning: the volume is full"), std::string::npos) << result.err;
  const json report = json::parse(test::read_text(output_ / "mb" / "report.json"));
  EXPECT_EQ(report["capacity_reached"], true);
  EXPECT_EQ(report["blocks"], 20);
  EXPECT_LE(report["bytes"].get<double>(), 32500.0);
}

TEST_F(IntrinsicRgbdTool, ErrorsNameTheProblem) {
  // (Each run pays the tool's start-up, about a second, so only two.)
  test::write_text(output_ / "no-frame.json", R"({"strokes": [{"type": "constant_shading", "points": [[40, 30]]}]})");
  test::ToolRun result = run("-o " + (output_ / "a").string() + " --strokes " + (output_ / "no-frame.json").string());
  EXPECT_NE(result.status, 0);
  EXPECT_NE(result.err.find("error: "), std::string::npos);
  EXPECT_NE(result.err.find("strokes[0] has no \"frame\""), std::string::npos) << result.err;
  EXPECT_FALSE(std::filesystem::exists(output_ / "a" / "report.json"));
  result = run("-o " + (output_ / "b").string() + " --reconstruct-only --frames 7:9");
  EXPECT_NE(result.status, 0);
  EXPECT_NE(result.err.find("error: --frames 7:9 selects no frame"), std::string::npos) << result.err;
  EXPECT_FALSE(std::filesystem::exists(output_ / "b" / "mesh.ply"));
}

TEST_F(IntrinsicRgbdTool, DecomposesEveryFrameWithFusionAndStrokes) {
  // A constant-shading stroke drawn on frame 1 reaches the other frames through the model.
  test::write_text(output_ / "strokes.json",
                   R"({"strokes": [{"type": "constant_shading", "radius_px": 6, "frame": 1, "points": [[70, 60], [90, 60]]}]})");
  const test::ToolRun result =
      run("-o " + (output_ / "video").string() + " --strokes " + (output_ / "strokes.json").string() + " --threads 2");
  ASSERT_EQ(result.status, 0) << result.err;
  const io::RgbdSequence sequence = io::RgbdSequence::open(sequence_->path());
  for (const io::RgbdFrameInfo& frame : sequence.frames()) {
    const io::IntrinsicLayers layers = io::read_layers(output_ / "video" / "frames" / (frame.name + ".exr"));
    ASSERT_FALSE(layers.stroke_id.empty()) << frame.name;
    std::size_t stroke_pixels = 0;
    for (const std::uint8_t id : layers.stroke_id.values()) stroke_pixels += id == 1;
    EXPECT_GT(stroke_pixels, 100u) << frame.name;
    EXPECT_TRUE(std::filesystem::exists(output_ / "video" / "previews" / (frame.name + ".albedo.png")));
  }
  EXPECT_EQ(io::read_tum_trajectory(output_ / "video" / "trajectory.txt").size(), static_cast<std::size_t>(kFrames));
  const io::PlyMesh mesh = io::read_ply(output_ / "video" / "mesh.ply");
  EXPECT_GT(mesh.positions.size(), 1000u);
  EXPECT_EQ(mesh.colors.size(), mesh.positions.size());
  ASSERT_FALSE(mesh.vertex_properties.empty());
  EXPECT_EQ(mesh.vertex_properties.front().first, "albedo_r");
  const json report = json::parse(test::read_text(output_ / "video" / "report.json"));
  EXPECT_EQ(report["fusion"], true);
  EXPECT_EQ(report["pass2"]["warm_frames"], kFrames);  // the whole model exists in pass 2
  EXPECT_EQ(report["pass1"]["warm_frames"], kFrames - 1);
  EXPECT_GT(report["strokes"][0]["voxels"].get<int>(), 0);
  EXPECT_EQ(report["per_frame"].size(), static_cast<std::size_t>(kFrames));
  EXPECT_EQ(report["per_frame"][2]["index"], 2);

  // The per-frame baseline: no frame starts from the model.
  const test::ToolRun alone = run("-o " + (output_ / "alone").string() + " --no-fusion --no-strokes --no-previews");
  ASSERT_EQ(alone.status, 0) << alone.err;
  const json alone_report = json::parse(test::read_text(output_ / "alone" / "report.json"));
  EXPECT_EQ(alone_report["fusion"], false);
  EXPECT_EQ(alone_report["pass2"]["warm_frames"], 0);
  EXPECT_TRUE(alone_report["strokes"].empty());
  EXPECT_FALSE(std::filesystem::exists(output_ / "alone" / "previews"));
}

TEST_F(IntrinsicRgbdTool, ABadFrameIsSkippedAndTheRestWritten) {
  // The sequence again, with frame 2's depth PNG cut short.
  const std::filesystem::path copy = output_ / "sequence";
  std::filesystem::copy(sequence_->path(), copy, std::filesystem::copy_options::recursive);
  const io::RgbdSequence sequence = io::RgbdSequence::open(copy);
  const io::RgbdFrameInfo& bad = sequence.frames()[2];
  std::filesystem::resize_file(bad.depth_path, 40);
  const auto run_on_copy = [&](const std::string& arguments) {
    return test::run_tool(INTRINSIC_RGBD_TOOL, copy.string() + " --depth-max 2.5 " + arguments, output_);
  };
  const std::string warning = "warning: frame 2 (" + bad.name + ") skipped: " + bad.depth_path.string();
  for (const std::string mode : {"video", "reconstruct"}) {
    const std::filesystem::path out = output_ / mode;
    const test::ToolRun result =
        run_on_copy("-o " + out.string() + (mode == "reconstruct" ? " --reconstruct-only" : " --no-previews"));
    EXPECT_EQ(result.status, 1 << 8) << mode << ": " << result.err;  // std::system's status of exit(1)
    EXPECT_NE(result.err.find(warning), std::string::npos) << mode << ": " << result.err;
    EXPECT_NE(result.err.find("1 of 4 frames could not be read"), std::string::npos) << result.err;
    const json report = json::parse(test::read_text(out / "report.json"));
    ASSERT_EQ(report["skipped_frames"].size(), 1u) << mode;
    EXPECT_EQ(report["skipped_frames"][0]["index"], 2);
    EXPECT_EQ(report["skipped_frames"][0]["name"], bad.name);
    EXPECT_EQ(report["per_frame"].size(), 3u) << mode;
    EXPECT_EQ(io::read_tum_trajectory(out / "trajectory.txt").size(), 3u) << mode;
    EXPECT_GT(io::read_ply(out / "mesh.ply").positions.size(), 1000u) << mode;
    if (mode == "video")
      for (std::size_t k = 0; k < sequence.size(); ++k)
        EXPECT_EQ(std::filesystem::exists(out / "frames" / (sequence.frames()[k].name + ".exr")), k != 2) << k;
  }

  const test::ToolRun stopped = run_on_copy("-o " + (output_ / "stopped").string() + " --on-bad-frame stop");
  EXPECT_NE(stopped.status, 0);
  EXPECT_NE(stopped.err.find("error: frame 2 (" + bad.name + "): " + bad.depth_path.string()), std::string::npos)
      << stopped.err;
  EXPECT_FALSE(std::filesystem::exists(output_ / "stopped"));
}

TEST_F(IntrinsicRgbdTool, NumberOptionsStateTheirBound) {
  // Rejected while parsing, before the sequence is read.
  test::ToolRun result = run("-o " + (output_ / "c").string() + " --reconstruct-only --voxel-size 0");
  EXPECT_NE(result.status, 0);
  EXPECT_NE(result.err.find("--voxel-size: must be > 0, got 0"), std::string::npos) << result.err;
  result = run("-o " + (output_ / "c").string() + " --reconstruct-only --threads -1");
  EXPECT_NE(result.status, 0);
  EXPECT_NE(result.err.find("--threads: must be >= 0, got -1"), std::string::npos) << result.err;
}

}  // namespace
}  // namespace intrinsic::tracking
