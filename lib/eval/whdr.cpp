#include "intrinsic/eval/whdr.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <map>
#include <sstream>

#include <nlohmann/json.hpp>

#include "intrinsic/core/error.hpp"

namespace intrinsic::eval {
namespace {

using nlohmann::json;

// Reads the fields of one entry of a judgement file; errors name the entry ("source:
// intrinsic_comparisons[4]: ...").
class Entry {
 public:
  Entry(const json& value, const std::string& source, const char* list, std::size_t index)
      : value_(value), source_(source), where_(std::string(list) + "[" + std::to_string(index) + "]") {
    if (!value.is_object()) fail("is not an object");
  }

  [[noreturn]] void fail(const std::string& what) const { throw ParseError(source_, where_ + ": " + what); }

  const json& field(const char* key) const {
    const auto it = value_.find(key);
    if (it == value_.end()) fail(std::string("has no '") + key + "'");
    return *it;
  }
  double number(const char* key) const {
    const json& v = field(key);
    if (!v.is_number()) fail(std::string("'") + key + "' is not a number");
    return v.get<double>();
  }
  long long integer(const char* key) const {
    const json& v = field(key);
    if (!v.is_number_integer()) fail(std::string("'") + key + "' is not an integer");
    return v.get<long long>();
  }
  bool boolean(const char* key) const {
    const json& v = field(key);
    if (!v.is_boolean()) fail(std::string("'") + key + "' is not true or false");
    return v.get<bool>();
  }

 private:
  const json& value_;
  const std::string& source_;
  std::string where_;
};

const json& list(const json& root, const char* key, const std::string& source) {
  const auto it = root.find(key);
  if (it == root.end()) throw ParseError(source, std::string("has no '") + key + "' list");
  if (!it->is_array()) throw ParseError(source, std::string("'") + key + "' is not a list");
  return *it;
}

int line_of(const std::string& text, std::size_t byte) {
  const auto end = text.begin() + static_cast<std::ptrdiff_t>(std::min(byte, text.size()));
  return 1 + static_cast<int>(std::count(text.begin(), end, '\n'));
}

// Bell et al.'s whdr.py: the pixel floor(x·cols), floor(y·rows), here clamped so x = 1 is valid.
double grey_at(const ImageF& reflectance, const JudgementPoint& point, double floor) {
  const int x = std::min(reflectance.width() - 1, static_cast<int>(point.x * reflectance.width()));
  const int y = std::min(reflectance.height() - 1, static_cast<int>(point.y * reflectance.height()));
  double sum = 0.0;
  for (int c = 0; c < reflectance.channels(); ++c) sum += reflectance(x, y, c);
  return std::max(floor, sum / reflectance.channels());
}

std::optional<double> ratio(double numerator, double denominator) {
  if (denominator > 0.0) return numerator / denominator;
  return std::nullopt;
}

}  // namespace

Judgements parse_judgements(const std::string& text, const std::string& source) {
  json root;
  try {
    root = json::parse(text);
  } catch (const json::parse_error& e) {
    throw ParseError(source, line_of(text, e.byte), std::string("invalid JSON: ") + e.what());
  }
  if (!root.is_object()) throw ParseError(source, "is not a JSON object");

  Judgements out;
  std::map<long long, std::size_t> index_of_id;
  const json& points = list(root, "intrinsic_points", source);
  for (std::size_t i = 0; i < points.size(); ++i) {
    const Entry entry(points[i], source, "intrinsic_points", i);
    JudgementPoint point;
    point.id = entry.integer("id");
    point.x = entry.number("x");
    point.y = entry.number("y");
    point.opaque = entry.boolean("opaque");
    if (!(point.x >= 0.0 && point.x <= 1.0 && point.y >= 0.0 && point.y <= 1.0))
      entry.fail("x and y must lie in [0, 1]");
    if (!index_of_id.emplace(point.id, out.points.size()).second)
      entry.fail("id " + std::to_string(point.id) + " appears twice");
    out.points.push_back(point);
  }

  const json& comparisons = list(root, "intrinsic_comparisons", source);
  for (std::size_t i = 0; i < comparisons.size(); ++i) {
    const Entry entry(comparisons[i], source, "intrinsic_comparisons", i);
    JudgementComparison comparison;
    for (const auto& [key, index] : {std::pair{"point1", &comparison.point1}, std::pair{"point2", &comparison.point2}}) {
      const long long id = entry.integer(key);
      const auto it = index_of_id.find(id);
      if (it == index_of_id.end())
        entry.fail(std::string("'") + key + "' = " + std::to_string(id) + " names no intrinsic_points entry");
      *index = it->second;
    }
    const json& darker = entry.field("darker");
    if (darker.is_string() && darker == "1") {
      comparison.darker = Darker::kFirst;
    } else if (darker.is_string() && darker == "2") {
      comparison.darker = Darker::kSecond;
    } else if (darker.is_string() && darker == "E") {
      comparison.darker = Darker::kEqual;
    } else if (!darker.is_null()) {
      entry.fail("'darker' must be \"1\", \"2\", \"E\" or null, is " + darker.dump());
    }
    const json& weight = entry.field("darker_score");
    if (weight.is_number()) {
      comparison.weight = weight.get<double>();
      if (!std::isfinite(*comparison.weight)) entry.fail("'darker_score' is not finite");
    } else if (!weight.is_null()) {
      entry.fail("'darker_score' must be a number or null, is " + weight.dump());
    }
    out.comparisons.push_back(comparison);
  }
  return out;
}

Judgements read_judgements(const std::filesystem::path& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw IoError(path.string() + ": cannot open judgement file");
  std::ostringstream text;
  text << in.rdbuf();
  if (in.bad()) throw IoError(path.string() + ": cannot read judgement file");
  return parse_judgements(text.str(), path.string());
}

void WhdrOptions::validate() const {
  require(delta >= 0.0 && std::isfinite(delta), "WhdrOptions.delta must be >= 0");
  require(min_reflectance > 0.0 && std::isfinite(min_reflectance), "WhdrOptions.min_reflectance must be > 0");
}

WhdrResult whdr(const ImageF& reflectance, const Judgements& judgements, const WhdrOptions& options) {
  options.validate();
  require(!reflectance.empty() && (reflectance.channels() == 1 || reflectance.channels() == 3),
          "whdr: the reflectance must be a non-empty image with 1 or 3 channels, has " +
              std::to_string(reflectance.channels()));
  WhdrResult result;
  double error_sum = 0.0, equal_error = 0.0, equal_weight = 0.0, inequal_error = 0.0, inequal_weight = 0.0;
  for (const JudgementComparison& comparison : judgements.comparisons) {
    require(comparison.point1 < judgements.points.size() && comparison.point2 < judgements.points.size(),
            "whdr: a comparison names a point index outside Judgements::points");
    const JudgementPoint& p1 = judgements.points[comparison.point1];
    const JudgementPoint& p2 = judgements.points[comparison.point2];
    if (!comparison.darker || !comparison.weight || !(*comparison.weight > 0.0) || !p1.opaque || !p2.opaque) {
      ++result.comparisons_skipped;
      continue;
    }
    const double r1 = grey_at(reflectance, p1, options.min_reflectance);
    const double r2 = grey_at(reflectance, p2, options.min_reflectance);
    Darker predicted = Darker::kEqual;
    if (r2 / r1 > 1.0 + options.delta)
      predicted = Darker::kFirst;
    else if (r1 / r2 > 1.0 + options.delta)
      predicted = Darker::kSecond;
    const double w = *comparison.weight;
    const double error = predicted != *comparison.darker ? w : 0.0;
    ++result.comparisons_counted;
    result.weight_sum += w;
    error_sum += error;
    if (*comparison.darker == Darker::kEqual) {
      equal_error += error;
      equal_weight += w;
    } else {
      inequal_error += error;
      inequal_weight += w;
    }
  }
  result.whdr = ratio(error_sum, result.weight_sum);
  result.whdr_equal = ratio(equal_error, equal_weight);
  result.whdr_inequal = ratio(inequal_error, inequal_weight);
  return result;
}

std::string WhdrResult::brief() const {
  auto text = [](const std::optional<double>& v) {
    if (!v) return std::string("n/a");
    char buffer[32];
    std::snprintf(buffer, sizeof buffer, "%.2f %%", 100.0 * *v);
    return std::string(buffer);
  };
  return "WHDR " + text(whdr) + " (equal " + text(whdr_equal) + ", unequal " + text(whdr_inequal) + ") over " +
         std::to_string(comparisons_counted) + " comparisons, " + std::to_string(comparisons_skipped) + " skipped";
}

}  // namespace intrinsic::eval
