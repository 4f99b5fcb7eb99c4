#include "intrinsic/io/stroke_file.hpp"

#include <algorithm>
#include <array>
#include <charconv>
#include <cmath>
#include <fstream>
#include <iterator>
#include <limits>
#include <nlohmann/json.hpp>

#include "intrinsic/core/error.hpp"
#include "intrinsic/io/atomic_file.hpp"
#include "intrinsic/io/image_io.hpp"

namespace intrinsic::io {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;

constexpr int kFormatVersion = 1;

constexpr std::array<std::pair<StrokeType, const char*>, 3> kTypeNames = {{
    {StrokeType::kConstantShading, "constant_shading"},
    {StrokeType::kConstantReflectance, "constant_reflectance"},
    {StrokeType::kRecolor, "recolor"},
}};

std::string field_of(std::size_t index, const char* field) {
  return "strokes[" + std::to_string(index) + "]" + (*field ? std::string(".") + field : "");
}

// The rules a stroke must meet however it was made (docs/strokes.md); returns the first
// problem as "strokes[i].field: what", or "" when there is none.
std::string stroke_problem(const Stroke& stroke, std::size_t index) {
  auto at = [&](const char* field, const std::string& what) {
    return field_of(index, field) + ": " + what;
  };
  if (!(std::isfinite(stroke.radius_px) && stroke.radius_px > 0.0f))
    return at("radius_px", "must be a finite number > 0, is " + std::to_string(stroke.radius_px));
  if (stroke.points.empty() && stroke.pixels.empty())
    return at("points", "a stroke needs at least one point (or pixel)");
  for (std::size_t k = 0; k < stroke.points.size(); ++k)
    if (!stroke.points[k].allFinite())
      return at("points", "point " + std::to_string(k) + " is not finite");
  for (std::size_t k = 0; k < stroke.pixels.size(); ++k)
    if ((stroke.pixels[k].array() < 0).any())
      return at("pixels", "pixel " + std::to_string(k) + " has a negative coordinate");
  if (stroke.frame && *stroke.frame < 0)
    return at("frame", "must be >= 0, is " + std::to_string(*stroke.frame));
  if (stroke.type == StrokeType::kRecolor)
    for (int c = 0; c < 3; ++c)
      if (!(stroke.color[c] >= 0.0f && stroke.color[c] <= 1.0f))
        return at("color", "components must lie in [0, 1] (linear RGB), component " +
                               std::to_string(c) + " is " + std::to_string(stroke.color[c]));
  return "";
}

// ---------------------------------------------------------------------------------------------
// Reading

// Whether `value` nests fewer than `limit` levels of arrays and objects; looks no deeper.
bool nests_less_than(const json& value, int limit) {
  if (!value.is_structured()) return true;
  if (limit <= 1) return false;
  return std::all_of(value.begin(), value.end(), [&](const json& item) { return nests_less_than(item, limit - 1); });
}

// A value as error messages show it. dump() recurses once per level of nesting, so a file of
// a few hundred kB of '[' would overflow the stack: deeply nested values show as their type.
std::string shown(const json& value) {
  constexpr int kMaxShownNesting = 32;
  if (nests_less_than(value, kMaxShownNesting)) return value.dump();
  return std::string("a deeply nested ") + value.type_name();
}

class StrokeParser {
 public:
  explicit StrokeParser(std::string file) : file_(std::move(file)) {}

  [[noreturn]] void fail(const std::string& where, const std::string& what) const {
    throw ParseError(file_, where + ": " + what);
  }

  float number(const json& value, const std::string& where) const {
    if (!value.is_number()) fail(where, "must be a number, is " + shown(value));
    const double v = value.get<double>();
    if (!std::isfinite(static_cast<float>(v)))
      fail(where, "must be a finite number, is " + shown(value));
    return static_cast<float>(v);
  }

  int integer(const json& value, const std::string& where) const {
    if (!value.is_number_integer() || value.get<double>() < std::numeric_limits<int>::min() ||
        value.get<double>() > std::numeric_limits<int>::max())
      fail(where, "must be an integer, is " + shown(value));
    return value.get<int>();
  }

  const json& pair(const json& value, const std::string& where) const {
    if (!value.is_array() || value.size() != 2)
      fail(where, "must be a pair [x, y], is " + shown(value));
    return value;
  }

  Stroke stroke(const json& object, std::size_t index) const {
    const std::string where = field_of(index, "");
    if (!object.is_object()) fail(where, "must be an object, is " + shown(object));
    static const char* const kFields[] = {"type", "points", "pixels", "radius_px",
                                          "fill", "frame",  "color"};
    for (const auto& [key, value] : object.items())
      if (std::none_of(std::begin(kFields), std::end(kFields),
                       [&key = key](const char* f) { return key == f; }))
        fail(where, "unknown field '" + key + "'");

    Stroke stroke;
    const std::string type_field = field_of(index, "type");
    if (!object.contains("type"))
      fail(type_field, "missing (constant_shading, constant_reflectance or recolor)");
    if (!object["type"].is_string())
      fail(type_field, "must be a string, is " + shown(object["type"]));
    const std::optional<StrokeType> type = parse_stroke_type(object["type"].get<std::string>());
    if (!type)
      fail(type_field, "unknown type " + shown(object["type"]) +
                           " (expected constant_shading, constant_reflectance or recolor)");
    stroke.type = *type;

    if (object.contains("points")) {
      const std::string field = field_of(index, "points");
      if (!object["points"].is_array()) fail(field, "must be an array of [x, y] pairs");
      for (std::size_t k = 0; k < object["points"].size(); ++k) {
        const std::string item = field + "[" + std::to_string(k) + "]";
        const json& p = pair(object["points"][k], item);
        stroke.points.emplace_back(number(p[0], item), number(p[1], item));
      }
    }
    if (object.contains("pixels")) {
      const std::string field = field_of(index, "pixels");
      if (!object["pixels"].is_array()) fail(field, "must be an array of [x, y] integer pairs");
      for (std::size_t k = 0; k < object["pixels"].size(); ++k) {
        const std::string item = field + "[" + std::to_string(k) + "]";
        const json& p = pair(object["pixels"][k], item);
        stroke.pixels.emplace_back(integer(p[0], item), integer(p[1], item));
      }
    }
    if (object.contains("radius_px"))
      stroke.radius_px = number(object["radius_px"], field_of(index, "radius_px"));
    if (object.contains("fill")) {
      if (!object["fill"].is_boolean())
        fail(field_of(index, "fill"), "must be true or false, is " + shown(object["fill"]));
      stroke.fill = object["fill"].get<bool>();
    }
    if (object.contains("frame")) stroke.frame = integer(object["frame"], field_of(index, "frame"));
    const std::string color_field = field_of(index, "color");
    if (object.contains("color")) {
      if (stroke.type != StrokeType::kRecolor)
        fail(color_field, "only recolor strokes have a color");
      const json& color = object["color"];
      if (!color.is_array() || color.size() != 3)
        fail(color_field, "must be [r, g, b], is " + shown(color));
      for (int c = 0; c < 3; ++c)
        stroke.color[c] = number(color[static_cast<std::size_t>(c)], color_field);
    } else if (stroke.type == StrokeType::kRecolor) {
      fail(color_field, "missing; recolor strokes need a linear RGB color");
    }
    if (const std::string problem = stroke_problem(stroke, index); !problem.empty())
      throw ParseError(file_, problem);
    return stroke;
  }

  std::vector<Stroke> strokes(const std::string& text) const {
    json root;
    try {
      root = json::parse(text);
    } catch (const json::parse_error& error) {
      // nlohmann reports the byte; people want the line.
      const auto end =
          text.begin() + static_cast<std::ptrdiff_t>(std::min(error.byte, text.size()));
      const int line = 1 + static_cast<int>(std::count(text.begin(), end, '\n'));
      throw ParseError(file_, line, std::string("invalid JSON: ") + error.what());
    } catch (const json::out_of_range& error) {
      // A number beyond double's range ("1e400") is an out_of_range, not a parse_error.
      throw ParseError(file_, std::string("invalid JSON: ") + error.what());
    }
    if (!root.is_object())
      fail("top level", "must be an object {\"version\": 1, \"strokes\": [...]}");
    for (const auto& [key, value] : root.items())
      if (key != "version" && key != "strokes") fail("top level", "unknown field '" + key + "'");
    if (root.contains("version") && root["version"] != kFormatVersion)
      fail("version",
           "unsupported version " + shown(root["version"]) + " (this library reads version 1)");
    if (!root.contains("strokes") || !root["strokes"].is_array())
      fail("strokes", "missing or not an array");
    std::vector<Stroke> strokes;
    for (std::size_t i = 0; i < root["strokes"].size(); ++i)
      strokes.push_back(stroke(root["strokes"][i], i));
    return strokes;
  }

 private:
  std::string file_;
};

// ---------------------------------------------------------------------------------------------
// Writing

// A float as the JSON number with the fewest digits that reads back as the same float.
json shortest(float value) {
  char buffer[32];
  const auto result = std::to_chars(buffer, buffer + sizeof buffer, value);
  double as_double = 0.0;
  std::from_chars(buffer, result.ptr, as_double);
  return as_double;
}

json to_json(const Stroke& stroke) {
  json object;
  object["type"] = to_string(stroke.type);
  object["radius_px"] = shortest(stroke.radius_px);
  object["fill"] = stroke.fill;
  if (stroke.frame) object["frame"] = *stroke.frame;
  if (stroke.type == StrokeType::kRecolor)
    object["color"] = {shortest(stroke.color[0]), shortest(stroke.color[1]),
                       shortest(stroke.color[2])};
  if (!stroke.points.empty()) {
    json points = json::array();
    for (const Eigen::Vector2f& p : stroke.points)
      points.push_back({shortest(p.x()), shortest(p.y())});
    object["points"] = std::move(points);
  }
  if (!stroke.pixels.empty()) {
    json pixels = json::array();
    for (const Eigen::Vector2i& p : stroke.pixels) pixels.push_back({p.x(), p.y()});
    object["pixels"] = std::move(pixels);
  }
  return object;
}

// ---------------------------------------------------------------------------------------------
// Scribble masks

enum class Scribble { kNone, kRed, kGreen };

}  // namespace

std::string to_string(StrokeType type) {
  for (const auto& [t, name] : kTypeNames)
    if (t == type) return name;
  throw InvalidArgument("to_string: unknown StrokeType " + std::to_string(static_cast<int>(type)));
}

std::optional<StrokeType> parse_stroke_type(const std::string& name) {
  for (const auto& [t, n] : kTypeNames)
    if (name == n) return t;
  return std::nullopt;
}

std::vector<Stroke> read_strokes(const fs::path& path) {
  if (!fs::is_regular_file(path)) throw IoError(path.string() + ": no such file");
  std::ifstream in(path, std::ios::binary);
  const std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  if (in.bad()) throw IoError(path.string() + ": cannot read");
  return StrokeParser(path.string()).strokes(text);
}

void write_strokes(const fs::path& path, const std::vector<Stroke>& strokes) {
  for (std::size_t i = 0; i < strokes.size(); ++i)
    if (const std::string problem = stroke_problem(strokes[i], i); !problem.empty())
      throw InvalidArgument(path.string() + ": " + problem);
  // One stroke a line: readable, and diffs stay small.
  std::string text = "{\"version\": " + std::to_string(kFormatVersion) + ", \"strokes\": [";
  for (std::size_t i = 0; i < strokes.size(); ++i)
    text += (i == 0 ? "\n  " : ",\n  ") + to_json(strokes[i]).dump();
  text += "\n]}\n";
  write_atomically(path, [&](const fs::path& temporary) {
    std::ofstream out(temporary, std::ios::binary);
    out << text;
    out.close();
    if (!out) throw IoError(path.string() + ": cannot write strokes");
  });
}

std::vector<Stroke> read_scribbles(const fs::path& path) {
  const ImageInfo info = read_image_info(path);
  const ImageU16 image = read_image_u16(path);
  // 128 of 255, at the file's bit depth.
  const std::uint16_t high = info.bits_per_channel == 16 ? 128 * 257 : 128;
  const int channels = image.channels();
  const bool has_alpha = channels == 2 || channels == 4;
  const int colour_channels = channels >= 3 ? 3 : 1;

  Image<Scribble> kinds(image.width(), image.height(), 1, Scribble::kNone);
  for (int y = 0; y < image.height(); ++y)
    for (int x = 0; x < image.width(); ++x) {
      const std::uint16_t* p = image.pixel(x, y);
      if (has_alpha && p[channels - 1] < high) continue;  // transparent
      const bool r = p[0] >= high;
      const bool g = p[colour_channels == 3 ? 1 : 0] >= high;
      const bool b = p[colour_channels == 3 ? 2 : 0] >= high;
      if (!r && !g && !b) continue;  // dark
      if (r && !g && !b) {
        kinds(x, y) = Scribble::kRed;
      } else if (g && !r && !b) {
        kinds(x, y) = Scribble::kGreen;
      } else {
        std::string colour;
        for (int c = 0; c < colour_channels; ++c) colour += (c ? ", " : "") + std::to_string(p[c]);
        throw ParseError(path.string(), "pixel (" + std::to_string(x) + ", " + std::to_string(y) +
                                            ") has colour (" + colour +
                                            "): scribble pixels must be red, green, dark or "
                                            "transparent (docs/strokes.md)");
      }
    }

  // 8-connected regions of one kind, in raster order of their first pixel.
  std::vector<Stroke> strokes;
  Image<std::uint8_t> visited(image.width(), image.height(), 1, 0);
  std::vector<Eigen::Vector2i> stack;
  for (int y = 0; y < image.height(); ++y)
    for (int x = 0; x < image.width(); ++x) {
      const Scribble kind = kinds(x, y);
      if (kind == Scribble::kNone || visited(x, y)) continue;
      Stroke stroke;
      stroke.type =
          kind == Scribble::kRed ? StrokeType::kConstantShading : StrokeType::kConstantReflectance;
      visited(x, y) = 1;
      stack.assign(1, Eigen::Vector2i(x, y));
      while (!stack.empty()) {
        const Eigen::Vector2i p = stack.back();
        stack.pop_back();
        stroke.pixels.push_back(p);
        for (int dy = -1; dy <= 1; ++dy)
          for (int dx = -1; dx <= 1; ++dx) {
            const int qx = p.x() + dx;
            const int qy = p.y() + dy;
            if (!kinds.contains(qx, qy) || visited(qx, qy) || kinds(qx, qy) != kind) continue;
            visited(qx, qy) = 1;
            stack.emplace_back(qx, qy);
          }
      }
      std::sort(stroke.pixels.begin(), stroke.pixels.end(),
                [](const Eigen::Vector2i& a, const Eigen::Vector2i& b) {
                  return a.y() != b.y() ? a.y() < b.y() : a.x() < b.x();
                });
      strokes.push_back(std::move(stroke));
    }
  return strokes;
}

}  // namespace intrinsic::io
