#include "intrinsic/eval/whdr.hpp"

#include <gtest/gtest.h>

#include "eval/fixtures.hpp"
#include "intrinsic/core/error.hpp"
#include "support/test_support.hpp"

namespace intrinsic::eval {
namespace {

using test::expect_error;

// Points 1..5 on a 10 x 10 image: 1 at pixel (0, 0), 2 at (5, 0), 3 at (9, 9), 4 not opaque,
// 5 at x = y = 1, clamped onto pixel (9, 9).
const char* const kPoints = R"(
  "intrinsic_points": [
    {"id": 1, "x": 0.05, "y": 0.05, "opaque": true, "sRGB": "ffffff"},
    {"id": 2, "x": 0.55, "y": 0.05, "opaque": true},
    {"id": 3, "x": 0.95, "y": 0.95, "opaque": true},
    {"id": 4, "x": 0.5, "y": 0.5, "opaque": false},
    {"id": 5, "x": 1.0, "y": 1.0, "opaque": true}
  ])";

std::string judgement_file(const std::string& comparisons) {
  return std::string("{") + kPoints + ",\n  \"intrinsic_comparisons\": [\n" + comparisons + "\n  ]\n}\n";
}

const char* const kComparisons = R"(
    {"point1": 1, "point2": 2, "darker": "E", "darker_score": 0.8},
    {"point1": 1, "point2": 3, "darker": "1", "darker_score": 1.0},
    {"point1": 1, "point2": 3, "darker": "2", "darker_score": 0.5},
    {"point1": 2, "point2": 3, "darker": "E", "darker_score": 0.6},
    {"point1": 1, "point2": 4, "darker": "1", "darker_score": 1.0},
    {"point1": 1, "point2": 2, "darker": null, "darker_score": null},
    {"point1": 1, "point2": 3, "darker": "1", "darker_score": 0.0},
    {"point1": 3, "point2": 5, "darker": "E", "darker_score": 0.9, "darker_method": "x"})";

// Grey (mean of RGB) reflectance 0.5 at (0, 0), 0.525 at (5, 0) (within δ of it), 1.0 at (9, 9).
ImageF reflectance() {
  ImageF r(10, 10, 3, 0.3f);
  r(0, 0, 0) = 0.3f, r(0, 0, 1) = 0.5f, r(0, 0, 2) = 0.7f;
  for (int c = 0; c < 3; ++c) r(5, 0, c) = 0.525f, r(9, 9, c) = 1.0f;
  return r;
}

TEST(Whdr, HandComputedScore) {
  intrinsic::test::TempDir dir;
  intrinsic::test::write_text(dir / "j.json", judgement_file(kComparisons));
  const Judgements judgements = read_judgements(dir / "j.json");
  ASSERT_EQ(judgements.points.size(), 5u);
  ASSERT_EQ(judgements.comparisons.size(), 8u);

  const WhdrResult result = whdr(reflectance(), judgements);
  // Counted: 0 (E, right), 1 ("1", right), 2 ("2", wrong: 0.5), 3 (E but 1.0/0.525 > 1.1: wrong,
  // 0.6), 7 (same pixel: E, right). Skipped: 4 (not opaque), 5 (no judgement), 6 (weight 0).
  EXPECT_EQ(result.comparisons_counted, 5u);
  EXPECT_EQ(result.comparisons_skipped, 3u);
  EXPECT_DOUBLE_EQ(result.weight_sum, 3.8);
  ASSERT_TRUE(result.whdr && result.whdr_equal && result.whdr_inequal);
  EXPECT_DOUBLE_EQ(*result.whdr, 1.1 / 3.8);
  EXPECT_DOUBLE_EQ(*result.whdr_equal, 0.6 / 2.3);
  EXPECT_DOUBLE_EQ(*result.whdr_inequal, 0.5 / 1.5);
  EXPECT_NE(result.brief().find("WHDR 28.95 %"), std::string::npos) << result.brief();
}

TEST(Whdr, DeltaIsTheEqualityThreshold) {
  // With δ = 1 %, the 5 % step between points 1 and 2 reads as "1 is darker": comparison 0 turns
  // wrong too.
  const Judgements judgements = parse_judgements(judgement_file(kComparisons), "memory");
  const WhdrResult result = whdr(reflectance(), judgements, {.delta = 0.01});
  EXPECT_DOUBLE_EQ(*result.whdr, (1.1 + 0.8) / 3.8);
}

TEST(Whdr, GreyReflectanceGivesTheSameAnswer) {
  const ImageF rgb = reflectance();
  ImageF grey(10, 10, 1);
  for (int y = 0; y < 10; ++y)
    for (int x = 0; x < 10; ++x) grey(x, y) = (rgb(x, y, 0) + rgb(x, y, 1) + rgb(x, y, 2)) / 3.0f;
  const Judgements judgements = parse_judgements(judgement_file(kComparisons), "memory");
  EXPECT_DOUBLE_EQ(*whdr(grey, judgements).whdr, *whdr(rgb, judgements).whdr);
}

TEST(Whdr, NoCountedComparisonGivesNoScore) {
  const Judgements judgements = parse_judgements(
      judgement_file(R"({"point1": 1, "point2": 4, "darker": "1", "darker_score": 1.0})"), "memory");
  const WhdrResult result = whdr(reflectance(), judgements);
  EXPECT_FALSE(result.whdr.has_value());
  EXPECT_EQ(result.comparisons_skipped, 1u);
}

TEST(Judgements, MalformedFilesNameTheFileAndEntry) {
  intrinsic::test::TempDir dir;
  const auto bad = [&](const std::string& text, std::initializer_list<std::string> parts) {
    intrinsic::test::write_text(dir / "bad.json", text);
    std::vector<std::string> all(parts);
    all.push_back((dir / "bad.json").string());
    try {
      read_judgements(dir / "bad.json");
      ADD_FAILURE() << "no ParseError for: " << text;
    } catch (const ParseError& e) {
      for (const std::string& part : all)
        EXPECT_NE(std::string(e.what()).find(part), std::string::npos) << "'" << e.what() << "' lacks '" << part << "'";
    }
  };
  const std::string good = R"({"point1": 1, "point2": 2, "darker": "E", "darker_score": 0.8},
    )";
  bad(judgement_file(good + R"({"point2": 2, "darker": "E", "darker_score": 0.8})"),
      {"intrinsic_comparisons[1]", "has no 'point1'"});
  bad(judgement_file(good + R"({"point1": 1, "point2": 17, "darker": "E", "darker_score": 0.8})"),
      {"intrinsic_comparisons[1]", "'point2' = 17 names no intrinsic_points entry"});
  bad(judgement_file(good + R"({"point1": 1, "point2": 2, "darker": "X", "darker_score": 0.8})"),
      {"intrinsic_comparisons[1]", "'darker' must be", "\"X\""});
  bad(judgement_file(good + R"({"point1": 1, "point2": 2, "darker": 1, "darker_score": 0.8})"),
      {"intrinsic_comparisons[1]", "'darker' must be"});
  bad(judgement_file(good + R"({"point1": 1, "point2": 2, "darker": "1", "darker_score": "high"})"),
      {"intrinsic_comparisons[1]", "'darker_score' must be a number or null"});
  bad(judgement_file(good + R"({"point1": "a", "point2": 2, "darker": "1", "darker_score": 1})"),
      {"intrinsic_comparisons[1]", "'point1' is not an integer"});
  bad(judgement_file(good + R"([1, 2])"), {"intrinsic_comparisons[1]", "is not an object"});
  bad(R"({"intrinsic_points": [{"id": 1, "x": 0.5, "y": 1.5, "opaque": true}], "intrinsic_comparisons": []})",
      {"intrinsic_points[0]", "[0, 1]"});
  bad(R"({"intrinsic_points": [{"id": 1, "x": 0.5, "y": 0.5, "opaque": 1}], "intrinsic_comparisons": []})",
      {"intrinsic_points[0]", "'opaque' is not true or false"});
  bad(R"({"intrinsic_points": [{"id": 1, "x": 0.5, "y": 0.5, "opaque": true},
                               {"id": 1, "x": 0.2, "y": 0.5, "opaque": true}], "intrinsic_comparisons": []})",
      {"intrinsic_points[1]", "id 1 appears twice"});
  bad(R"({"intrinsic_points": []})", {"has no 'intrinsic_comparisons' list"});
  bad(R"({"intrinsic_points": {}, "intrinsic_comparisons": []})", {"'intrinsic_points' is not a list"});
  bad("[]", {"is not a JSON object"});
  // A syntax error on the third line is reported there.
  bad("{\n\"intrinsic_points\": [],\n\"intrinsic_comparisons\": [,]\n}", {":3:", "invalid JSON"});
}

TEST(Judgements, MissingFileIsAnIoError) {
  expect_error<IoError>([] { read_judgements("/nonexistent/judgements.json"); }, {"/nonexistent/judgements.json"});
}

TEST(Whdr, BadOptionsAndImages) {
  const Judgements judgements = parse_judgements(judgement_file(kComparisons), "memory");
  expect_error<InvalidArgument>([&] { whdr(reflectance(), judgements, {.delta = -0.1}); }, {"WhdrOptions.delta"});
  expect_error<InvalidArgument>([&] { whdr(ImageF(10, 10, 2), judgements); }, {"1 or 3 channels"});
}

}  // namespace
}  // namespace intrinsic::eval
