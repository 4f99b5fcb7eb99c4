// End-to-end runs of the intrinsic-eval tool on files the test writes.
#include <gtest/gtest.h>


#include <nlohmann/json.hpp>

#include "eval/fixtures.hpp"
#include "intrinsic/io/image_io.hpp"
#include "intrinsic/io/layers.hpp"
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
}

}  // namespace
}  // namespace intrinsic::eval
