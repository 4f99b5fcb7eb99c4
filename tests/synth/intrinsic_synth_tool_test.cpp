// End-to-end runs of the intrinsic-synth tool.

#include <gtest/gtest.h>

#include "intrinsic/io/colmap.hpp"
#include "intrinsic/io/image_io.hpp"
#include "intrinsic/io/rgbd_sequence.hpp"
#include "support/test_support.hpp"

namespace intrinsic {
namespace {

namespace fs = std::filesystem;
using test::ToolRun;

test::ToolRun run_tool(const test::TempDir& dir, const std::string& arguments) {
  return test::run_tool(INTRINSIC_SYNTH_TOOL, arguments, dir);
}

bool same_pixels(const fs::path& a, const fs::path& b) {
  const ImageF x = io::read_image(a, ColorEncoding::kLinear), y = io::read_image(b, ColorEncoding::kLinear);
  return test::bit_identical(x, y);
}

TEST(IntrinsicSynthTool, HelpNamesBothCommands) {
  const test::TempDir dir;
  const ToolRun run = run_tool(dir, "--help");
  EXPECT_EQ(run.status, 0);
  EXPECT_NE(run.out.find("rgbd"), std::string::npos);
  EXPECT_NE(run.out.find("collection"), std::string::npos);
  EXPECT_NE(run.out.find("--threads"), std::string::npos);
}

TEST(IntrinsicSynthTool, RgbdSequenceIsReadableAndThreadIndependent) {
  const test::TempDir dir;
  const std::string args = " --frames 3 --size 64x48 --depth-noise --seed 4";
  const ToolRun one = run_tool(dir, "--threads 1 rgbd -o " + (dir / "one").string() + args);
  ASSERT_EQ(one.status, 0) << one.err;
  EXPECT_NE(one.out.find("3 frames"), std::string::npos) << one.out;
  const ToolRun two = run_tool(dir, "--threads 2 rgbd -o " + (dir / "two").string() + args);
  ASSERT_EQ(two.status, 0) << two.err;
  const io::RgbdSequence sequence = io::RgbdSequence::open(dir / "one");
  ASSERT_EQ(sequence.size(), 3u);
  EXPECT_EQ(sequence.camera().width, 64);
  EXPECT_TRUE(sequence.has_ground_truth());
  for (const io::RgbdFrameInfo& frame : sequence.frames())
    for (const std::string folder : {"rgb/", "depth/", "depth_noisy/"}) {
      const std::string png = folder + frame.name + ".png";
      EXPECT_TRUE(same_pixels(dir / "one" / png, dir / "two" / png)) << png;
    }
  for (const std::string file : {"groundtruth.txt", "associations.txt", "camera.json"})
    EXPECT_EQ(test::read_text(dir / "one" / file), test::read_text(dir / "two" / file)) << file;
  // Nothing else is left beside the outputs (no staging folders).
  int entries = 0;
  for ([[maybe_unused]] const auto& entry : fs::directory_iterator(dir.path())) ++entries;
  EXPECT_EQ(entries, 4);  // one, two, stdout, stderr
}

TEST(IntrinsicSynthTool, RefusesANonEmptyFolderUnlessForced) {
  const test::TempDir dir;
  test::write_text(dir / "out" / "keep.txt", "mine");
  const ToolRun refused = run_tool(dir, "rgbd -o " + (dir / "out").string() + " --frames 1 --size 32x24");
  EXPECT_NE(refused.status, 0);
  EXPECT_NE(refused.err.find("error:"), std::string::npos);
  EXPECT_NE(refused.err.find("--force"), std::string::npos) << refused.err;
  EXPECT_EQ(test::read_text(dir / "out" / "keep.txt"), "mine");
  const ToolRun forced = run_tool(dir, "rgbd -o " + (dir / "out").string() + " --frames 1 --size 32x24 --force");
  ASSERT_EQ(forced.status, 0) << forced.err;
  EXPECT_FALSE(fs::exists(dir / "out" / "keep.txt"));
  EXPECT_TRUE(fs::exists(dir / "out" / "rgb.txt"));
}

TEST(IntrinsicSynthTool, RejectsBadArguments) {
  const test::TempDir dir;
  const ToolRun size = run_tool(dir, "rgbd -o " + (dir / "a").string() + " --size 64by48");
  EXPECT_NE(size.status, 0);
  EXPECT_NE(size.err.find("--size"), std::string::npos) << size.err;
  EXPECT_FALSE(fs::exists(dir / "a"));
  const ToolRun views = run_tool(dir, "collection -o " + (dir / "b").string() + " --views 1");
  EXPECT_NE(views.status, 0);
  EXPECT_NE(views.err.find("--views"), std::string::npos) << views.err;
}

TEST(IntrinsicSynthTool, CollectionWithAnExactModel) {
  const test::TempDir dir;
  const ToolRun run =
      run_tool(dir, "collection -o " + (dir / "fac").string() + " --views 3 --size 64x48 --points-per-view 40");
  ASSERT_EQ(run.status, 0) << run.err;
  const io::ColmapModel model = io::read_colmap_model(dir / "fac" / "sparse");
  EXPECT_EQ(model.images.size(), 3u);
  EXPECT_GT(model.points.size(), 10u);
  for (const auto& [id, image] : model.images) EXPECT_TRUE(fs::is_regular_file(dir / "fac" / "images" / image.name));
  EXPECT_TRUE(fs::is_regular_file(dir / "fac" / "cameras.json"));
}

}  // namespace
}  // namespace intrinsic
