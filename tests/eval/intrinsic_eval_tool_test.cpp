// End-to-end runs of the intrinsic-eval tool on files the test writes.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <string>

#include <nlohmann/json.hpp>

#include "eval/fixtures.hpp"
#include "intrinsic/io/image_io.hpp"
#include "intrinsic/io/layers.hpp"
#include "intrinsic/io/rgbd_sequence.hpp"
#include "support/test_support.hpp"

namespace intrinsic::eval {
namespace {

using nlohmann::json;
using test::image_from;
using intrinsic::test::ToolRun;

ToolRun run_tool(const intrinsic::test::TempDir& dir, const std::string& arguments) {
  return intrinsic::test::run_tool(INTRINSIC_EVAL_TOOL, arguments, dir);
}

// Values exactly representable in half floats. Albedo truth: red 1 | 2 (left | right half),
// green 2 | 1, blue 1.5; grey shading truth 1 | 2; the prediction is 1 everywhere.
class IntrinsicEvalTool : public ::testing::Test {
 protected:
  void SetUp() override {
    const ImageF truth_albedo = image_from(20, 20, 3, [](int x, int, int c) {
      if (c == 2) return 1.5;
      return (x < 10) == (c == 0) ? 1.0 : 2.0;
    });
    const ImageF truth_shading = image_from(20, 20, 1, [](int x, int, int) { return x < 10 ? 1.0 : 2.0; });
    io::write_exr(dir_ / "albedo.exr", truth_albedo);
    io::write_exr(dir_ / "shading.exr", truth_shading);
    io::IntrinsicLayers layers;
    layers.input = ImageF(20, 20, 3, 1.0f);
    layers.albedo = ImageF(20, 20, 3, 1.0f);
    layers.shading = ImageF(20, 20, 1, 1.0f);
    io::write_layers(dir_ / "pred.exr", layers);
  }

  std::string image_arguments() const {
    return "image --pred " + (dir_ / "pred.exr").string() + " --albedo " + (dir_ / "albedo.exr").string() +
           " --shading " + (dir_ / "shading.exr").string();
  }

  intrinsic::test::TempDir dir_;
};

TEST_F(IntrinsicEvalTool, ImagePrintsEveryMetric) {
  // The top half only: the same hand-computed values (see decomposition_errors_test).
  io::write_png(dir_ / "mask.png", image_from(20, 20, 1, [](int, int y, int) { return y < 10 ? 1.0 : 0.0; }));
  const ToolRun run = run_tool(dir_, image_arguments() + " --mask " + (dir_ / "mask.png").string() + " --threads 1");
  ASSERT_EQ(run.status, 0) << run.err;
  const json out = json::parse(run.out);
  EXPECT_EQ(out["width"], 20);
  EXPECT_EQ(out["evaluated_pixels"], 200);
  EXPECT_DOUBLE_EQ(out["albedo"]["mse"].get<double>(), (0.5 + 0.5 + 0.25) / 3.0);
  EXPECT_DOUBLE_EQ(out["albedo"]["si_mse"].get<double>(), 0.5 / 3.0);
  EXPECT_NEAR(out["albedo"]["lmse"].get<double>(), 0.0, 1e-14);
  EXPECT_DOUBLE_EQ(out["shading"]["mse"].get<double>(), 0.5);
  EXPECT_DOUBLE_EQ(out["shading"]["si_mse"].get<double>(), 0.25);
  EXPECT_DOUBLE_EQ(out["shading"]["lmse"].get<double>(), 0.1);
  EXPECT_EQ(out["shading"]["lmse_per_channel"].size(), 3u);
  EXPECT_DOUBLE_EQ(out["mit_lmse"].get<double>(), 0.05);
  EXPECT_NEAR(out["mit_lmse_per_channel"].get<double>(), (0.1 + 0.1 + 0.05) / 3.0, 1e-14);
}

TEST_F(IntrinsicEvalTool, SizeMismatchAndMissingFilesAreClearErrors) {
  io::write_exr(dir_ / "small.exr", ImageF(10, 20, 3, 1.0f));
  ToolRun run = run_tool(dir_, "image --pred " + (dir_ / "pred.exr").string() + " --albedo " +
                               (dir_ / "small.exr").string() + " --shading " + (dir_ / "shading.exr").string());
  EXPECT_NE(run.status, 0);
  EXPECT_NE(run.err.find("error: size mismatch: --albedo"), std::string::npos) << run.err;
  EXPECT_NE(run.err.find("is 10x20 but --pred"), std::string::npos) << run.err;
  EXPECT_TRUE(run.out.empty());

  run = run_tool(dir_, "image --pred " + (dir_ / "missing.exr").string() + " --albedo " +
                           (dir_ / "albedo.exr").string() + " --shading " + (dir_ / "shading.exr").string());
  EXPECT_NE(run.status, 0);
  EXPECT_NE(run.err.find("missing.exr"), std::string::npos) << run.err;
}

TEST_F(IntrinsicEvalTool, WhdrScoresAJudgementFile) {
  // Albedo grey 1 left, 2 right. Comparison 0: humans say point 1 (left) is darker, right;
  // comparison 1: humans say equal, wrong (weight 0.25); comparison 2 names a non-opaque point.
  io::IntrinsicLayers layers;
  layers.input = image_from(20, 20, 3, [](int x, int, int) { return x < 10 ? 1.0 : 2.0; });
  layers.albedo = layers.input;
  layers.shading = ImageF(20, 20, 1, 1.0f);
  io::write_layers(dir_ / "steps.exr", layers);
  intrinsic::test::write_text(dir_ / "j.json", R"({
    "intrinsic_points": [{"id": 1, "x": 0.1, "y": 0.5, "opaque": true},
                         {"id": 2, "x": 0.9, "y": 0.5, "opaque": true},
                         {"id": 3, "x": 0.5, "y": 0.5, "opaque": false}],
    "intrinsic_comparisons": [{"point1": 1, "point2": 2, "darker": "1", "darker_score": 0.75},
                              {"point1": 1, "point2": 2, "darker": "E", "darker_score": 0.25},
                              {"point1": 1, "point2": 3, "darker": "E", "darker_score": 1.0}]})");
  const ToolRun run = run_tool(dir_, "whdr --pred " + (dir_ / "steps.exr").string() + " --judgements " +
                                     (dir_ / "j.json").string());
  ASSERT_EQ(run.status, 0) << run.err;
  const json out = json::parse(run.out);
  EXPECT_DOUBLE_EQ(out["whdr"].get<double>(), 0.25);
  EXPECT_DOUBLE_EQ(out["whdr_equal"].get<double>(), 1.0);
  EXPECT_DOUBLE_EQ(out["whdr_inequal"].get<double>(), 0.0);
  EXPECT_EQ(out["comparisons_counted"], 2);
  EXPECT_EQ(out["comparisons_skipped"], 1);

  intrinsic::test::write_text(dir_ / "bad.json", R"({"intrinsic_points": [], "intrinsic_comparisons": [
      {"point1": 1, "point2": 2, "darker": "E", "darker_score": 0.25}]})");
  const ToolRun bad = run_tool(dir_, "whdr --pred " + (dir_ / "steps.exr").string() + " --judgements " +
                                     (dir_ / "bad.json").string());
  EXPECT_NE(bad.status, 0);
  EXPECT_NE(bad.err.find("bad.json: intrinsic_comparisons[0]"), std::string::npos) << bad.err;
}

TEST_F(IntrinsicEvalTool, HelpNamesTheCommands) {
  const ToolRun run = run_tool(dir_, "--help");
  EXPECT_EQ(run.status, 0);
  EXPECT_NE(run.out.find("image"), std::string::npos);
  EXPECT_NE(run.out.find("whdr"), std::string::npos);
  EXPECT_NE(run.out.find("temporal"), std::string::npos);

  const ToolRun temporal = run_tool(dir_, "temporal --help");
  EXPECT_EQ(temporal.status, 0);
  EXPECT_NE(temporal.out.find("scale_aligned"), std::string::npos) << temporal.out;
  EXPECT_NE(temporal.out.find("--trajectory"), std::string::npos) << temporal.out;
}

// ---- temporal ---------------------------------------------------------------------------------

// A tiny TUM sequence: a wall 2 m in front of a 40x30 camera (fx = fy = 40) that slides right by
// 5 cm a frame, so every frame sees the wall one pixel further left than the one before (sub-pixel
// rounding aside, correspondences fall on pixel centres). The albedo is painted on the wall: frame
// k shows wall column u = x + k at pixel x, in values exact in half floats.
class IntrinsicEvalTemporal : public ::testing::Test {
 protected:
  static constexpr int kWidth = 40;
  static constexpr int kHeight = 30;
  static constexpr int kFrames = 4;

  static std::string name(int k) {
    char text[32];
    std::snprintf(text, sizeof text, "%.6f", timestamp(k));
    return text;
  }
  static double timestamp(int k) { return 100.0 + 0.25 * k; }
  static double offset(int k) { return 0.05 * k; }

  // Wall albedo of frame k: 0.25 ... 1 in steps of 1/16, different per channel.
  static ImageF albedo(int k, float scale = 1.0f) {
    return test::image_from(kWidth, kHeight, 3, [&](int x, int y, int c) {
      return scale * (0.25 + ((7 * (x + k) + 3 * y + 5 * c) % 13) / 16.0);
    });
  }

  void SetUp() override {
    const std::filesystem::path seq = dir_ / "seq";
    PinholeCamera camera;
    camera.width = kWidth;
    camera.height = kHeight;
    camera.fx = camera.fy = 40.0f;
    camera.cx = 19.5f;
    camera.cy = 14.5f;
    io::write_camera_json(seq / "camera.json", camera, 5000.0);
    std::string rgb = "# timestamp filename\n", depth = rgb, truth = "# timestamp tx ty tz qx qy qz qw\n";
    for (int k = 0; k < kFrames; ++k) {
      io::write_png(seq / "rgb" / (name(k) + ".png"), albedo(k));
      io::write_depth_png(seq / "depth" / (name(k) + ".png"), ImageF(kWidth, kHeight, 1, 2.0f), 5000.0);
      rgb += name(k) + " rgb/" + name(k) + ".png\n";
      depth += name(k) + " depth/" + name(k) + ".png\n";
      truth += name(k) + " " + std::to_string(offset(k)) + " 0 0 0 0 0 1\n";
    }
    intrinsic::test::write_text(seq / "rgb.txt", rgb);
    intrinsic::test::write_text(seq / "depth.txt", depth);
    intrinsic::test::write_text(seq / "groundtruth.txt", truth);
  }

  // Layers EXRs for frames [0, frames) into `folder`, odd frames' albedo scaled by `odd_scale`.
  void write_prediction(const std::string& folder, float odd_scale = 1.0f, int frames = kFrames) const {
    std::filesystem::create_directories(dir_ / folder);
    for (int k = 0; k < frames; ++k) {
      io::IntrinsicLayers layers;
      layers.albedo = albedo(k, k % 2 == 1 ? odd_scale : 1.0f);
      layers.input = layers.albedo;
      layers.shading = ImageF(kWidth, kHeight, 1, 1.0f);
      io::write_layers(dir_ / folder / (name(k) + ".exr"), layers);
    }
  }

  std::string arguments(const std::string& pred) const {
    return "temporal --pred " + (dir_ / pred).string() + " --sequence " + (dir_ / "seq").string();
  }

  intrinsic::test::TempDir dir_;
};

TEST_F(IntrinsicEvalTemporal, TrueAlbedoIsStable) {
  write_prediction("exact");
  const ToolRun run = run_tool(dir_, arguments("exact") + " --threads 1");
  ASSERT_EQ(run.status, 0) << run.err;
  const json out = json::parse(run.out);
  EXPECT_EQ(out["layout"], "tum");
  EXPECT_EQ(out["poses"], "ground truth");
  EXPECT_EQ(out["frames"], kFrames);
  EXPECT_EQ(out["pairs"], kFrames - 1);
  EXPECT_EQ(out["candidates"], (kFrames - 1) * kWidth * kHeight);
  EXPECT_EQ(out["outside"], (kFrames - 1) * kHeight);  // column 0 leaves the next frame
  EXPECT_EQ(out["occluded"], 0);
  EXPECT_EQ(out["raw"]["count"], (kFrames - 1) * (kWidth - 1) * kHeight);
  EXPECT_LT(out["raw"]["mean"].get<double>(), 1e-3);
  EXPECT_LT(out["raw"]["max"].get<double>(), 1e-2);
  EXPECT_DOUBLE_EQ(out["raw"]["fraction_within"].get<double>(), 1.0);
  EXPECT_LT(out["scale_aligned"]["mean"].get<double>(), 1e-3);
  for (const char* key : {"count", "mean", "median", "rms", "max", "fraction_within"})
    EXPECT_TRUE(out["scale_aligned"].contains(key)) << key;
  ASSERT_EQ(out["per_frame"].size(), static_cast<std::size_t>(kFrames));
  EXPECT_EQ(out["per_frame"][1]["name"], name(1));

  const ToolRun brief = run_tool(dir_, arguments("exact") + " --brief");
  ASSERT_EQ(brief.status, 0) << brief.err;
  EXPECT_NE(brief.out.find("3 frame pairs"), std::string::npos) << brief.out;
  EXPECT_EQ(brief.out.find('\n'), brief.out.size() - 1) << brief.out;
}

TEST_F(IntrinsicEvalTemporal, FlickeringScaleIsRawErrorAndAlignsAway) {
  // Poses from a trajectory file whose time stamps are 50 microseconds off the frames'.
  write_prediction("flicker", 2.0f);
  std::string trajectory;
  for (int k = 0; k < kFrames; ++k)
    trajectory += std::to_string(timestamp(k) + 5e-5) + " " + std::to_string(offset(k)) + " 0 0 0 0 0 1\n";
  intrinsic::test::write_text(dir_ / "trajectory.txt", trajectory);
  const ToolRun run = run_tool(dir_, arguments("flicker") + " --trajectory " + (dir_ / "trajectory.txt").string());
  ASSERT_EQ(run.status, 0) << run.err;
  const json out = json::parse(run.out);
  EXPECT_EQ(out["poses"], (dir_ / "trajectory.txt").string());
  EXPECT_NEAR(out["raw"]["mean"].get<double>(), std::log(2.0), 0.01);
  EXPECT_NEAR(out["raw"]["median"].get<double>(), std::log(2.0), 0.01);
  EXPECT_DOUBLE_EQ(out["raw"]["fraction_within"].get<double>(), 0.0);
  EXPECT_LT(out["scale_aligned"]["mean"].get<double>(), 1e-3);
  EXPECT_NEAR(out["per_frame"][1]["log_offset"].get<double>() - out["per_frame"][0]["log_offset"].get<double>(),
              -std::log(2.0), 1e-3);

  // A trajectory that lacks frame 2's time stamp.
  intrinsic::test::write_text(dir_ / "short.txt", std::to_string(timestamp(0)) + " 0 0 0 0 0 0 1\n" +
                                                      std::to_string(timestamp(1)) + " 0.05 0 0 0 0 0 1\n" +
                                                      std::to_string(timestamp(3) + 0.01) + " 0.15 0 0 0 0 0 1\n");
  const ToolRun gap = run_tool(dir_, arguments("flicker") + " --trajectory " + (dir_ / "short.txt").string());
  EXPECT_NE(gap.status, 0);
  EXPECT_NE(gap.err.find("error: --trajectory"), std::string::npos) << gap.err;
  EXPECT_NE(gap.err.find("no pose for frame " + name(2)), std::string::npos) << gap.err;
  EXPECT_TRUE(gap.out.empty());
}

TEST_F(IntrinsicEvalTemporal, MissingAndMismatchedInputsAreClearErrors) {
  // Frames 0-1 only: fine for --frames 0:2, an error naming frame 2's file otherwise.
  write_prediction("partial", 1.0f, 2);
  const ToolRun two = run_tool(dir_, arguments("partial") + " --frames 0:2");
  ASSERT_EQ(two.status, 0) << two.err;
  EXPECT_EQ(json::parse(two.out)["pairs"], 1);

  ToolRun run = run_tool(dir_, arguments("partial"));
  EXPECT_NE(run.status, 0);
  EXPECT_NE(run.err.find("error: missing prediction " + (dir_ / "partial" / (name(2) + ".exr")).string()),
            std::string::npos)
      << run.err;
  EXPECT_NE(run.err.find("and 1 more"), std::string::npos) << run.err;
  EXPECT_TRUE(run.out.empty());

  run = run_tool(dir_, arguments("nowhere"));
  EXPECT_NE(run.status, 0);
  EXPECT_NE(run.err.find("error: --pred " + (dir_ / "nowhere").string() + ": no such folder"), std::string::npos)
      << run.err;

  run = run_tool(dir_, "temporal --pred " + (dir_ / "partial").string() + " --sequence " + (dir_ / "noseq").string());
  EXPECT_NE(run.status, 0);
  EXPECT_NE(run.err.find("error: --sequence"), std::string::npos) << run.err;

  io::IntrinsicLayers small;
  small.albedo = ImageF(20, 30, 3, 0.5f);
  small.input = small.albedo;
  small.shading = ImageF(20, 30, 1, 1.0f);
  io::write_layers(dir_ / "partial" / (name(1) + ".exr"), small);
  run = run_tool(dir_, arguments("partial") + " --frames 0:2");
  EXPECT_NE(run.status, 0);
  EXPECT_NE(run.err.find("error: size mismatch: --pred"), std::string::npos) << run.err;
  EXPECT_NE(run.err.find("is 20x30 but the sequence's camera is 40x30"), std::string::npos) << run.err;

  // A sequence without ground truth needs --trajectory.
  std::filesystem::remove(dir_ / "seq" / "groundtruth.txt");
  write_prediction("exact");
  run = run_tool(dir_, arguments("exact"));
  EXPECT_NE(run.status, 0);
  EXPECT_NE(run.err.find("has no ground-truth pose"), std::string::npos) << run.err;
}

}  // namespace
}  // namespace intrinsic::eval
