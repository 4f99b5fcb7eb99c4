#include "intrinsic/io/ply.hpp"

#include <algorithm>
#include <bit>
#include <charconv>
#include <fstream>
#include <iterator>
#include <limits>
#include <optional>
#include <sstream>
#include <string_view>

#include "intrinsic/core/error.hpp"
#include "intrinsic/core/version.hpp"
#include "intrinsic/io/atomic_file.hpp"

namespace intrinsic::io {
namespace {

namespace fs = std::filesystem;

// ---------------------------------------------------------------------------------------------
// Scalar types and little-endian encoding

enum class Type { kInt8, kUint8, kInt16, kUint16, kInt32, kUint32, kFloat32, kFloat64 };

std::optional<Type> parse_type(std::string_view name) {
  static constexpr std::pair<std::string_view, Type> kNames[] = {
      {"char", Type::kInt8},      {"int8", Type::kInt8},       {"uchar", Type::kUint8},
      {"uint8", Type::kUint8},    {"short", Type::kInt16},     {"int16", Type::kInt16},
      {"ushort", Type::kUint16},  {"uint16", Type::kUint16},   {"int", Type::kInt32},
      {"int32", Type::kInt32},    {"uint", Type::kUint32},     {"uint32", Type::kUint32},
      {"float", Type::kFloat32},  {"float32", Type::kFloat32}, {"double", Type::kFloat64},
      {"float64", Type::kFloat64}};
  for (const auto& [n, t] : kNames)
    if (n == name) return t;
  return std::nullopt;
}

std::size_t size_of(Type type) {
  switch (type) {
    case Type::kInt8:
    case Type::kUint8: return 1;
    case Type::kInt16:
    case Type::kUint16: return 2;
    case Type::kInt32:
    case Type::kUint32:
    case Type::kFloat32: return 4;
    case Type::kFloat64: return 8;
  }
  return 0;
}

bool is_integer(Type type) { return type != Type::kFloat32 && type != Type::kFloat64; }

// The unsigned integer type of the same width as T, for byte-order independent encoding.
template <typename T>
using Bits = std::conditional_t<
    sizeof(T) == 1, std::uint8_t,
    std::conditional_t<sizeof(T) == 2, std::uint16_t,
                       std::conditional_t<sizeof(T) == 4, std::uint32_t, std::uint64_t>>>;

template <typename T>
void put_le(std::string& out, T value) {
  auto bits = std::bit_cast<Bits<T>>(value);
  for (std::size_t i = 0; i < sizeof(T); ++i) {
    out.push_back(static_cast<char>(bits & 0xFF));
    bits = static_cast<Bits<T>>(bits >> 8);
  }
}

template <typename T>
T get_le(const char* bytes) {
  Bits<T> bits = 0;
  for (std::size_t i = sizeof(T); i-- > 0;)
    bits = static_cast<Bits<T>>((bits << 8) | static_cast<unsigned char>(bytes[i]));
  return std::bit_cast<T>(bits);
}

// ---------------------------------------------------------------------------------------------
// Header

struct Property {
  std::string name;
  Type type = Type::kFloat32;  // the item type for lists
  bool is_list = false;
  Type count_type = Type::kUint8;
};

struct Element {
  std::string name;
  std::size_t count = 0;
  std::vector<Property> properties;
  int line = 0;

  int find(std::string_view property) const {
    for (std::size_t i = 0; i < properties.size(); ++i)
      if (properties[i].name == property) return static_cast<int>(i);
    return -1;
  }
};

enum class Format { kAscii, kBinaryLittleEndian };

struct Header {
  Format format = Format::kAscii;
  std::vector<Element> elements;
  std::size_t data_offset = 0;  // first byte after "end_header\n"
  int data_line = 0;            // the line the data starts on (ASCII)
};

std::vector<std::string_view> split_words(std::string_view line) {
  std::vector<std::string_view> words;
  std::size_t i = 0;
  while (i < line.size()) {
    while (i < line.size() && (line[i] == ' ' || line[i] == '\t')) ++i;
    const std::size_t start = i;
    while (i < line.size() && line[i] != ' ' && line[i] != '\t') ++i;
    if (i > start) words.push_back(line.substr(start, i - start));
  }
  return words;
}

Header parse_header(const std::string& file, std::string_view text) {
  Header header;
  bool have_format = false;
  std::size_t pos = 0;
  for (int line_number = 1;; ++line_number) {
    const std::size_t end = text.find('\n', pos);
    if (end == std::string_view::npos)
      throw ParseError(file, line_number, "header ends without 'end_header'");
    std::string_view line = text.substr(pos, end - pos);
    pos = end + 1;
    if (!line.empty() && line.back() == '\r') line.remove_suffix(1);
    auto fail = [&](const std::string& what) { return ParseError(file, line_number, what); };

    if (line_number == 1) {
      if (line != "ply") throw fail("not a PLY file (the first line is not 'ply')");
      continue;
    }
    const std::vector<std::string_view> words = split_words(line);
    if (words.empty()) continue;
    const std::string_view keyword = words[0];
    if (keyword == "comment" || keyword == "obj_info") continue;
    if (keyword == "end_header") {
      if (!have_format) throw fail("'end_header' before the 'format' line");
      header.data_offset = pos;
      header.data_line = line_number + 1;
      return header;
    }
    if (keyword == "format") {
      if (have_format) throw fail("second 'format' line");
      if (words.size() != 3) throw fail("expected 'format <ascii|binary_little_endian> 1.0'");
      if (words[2] != "1.0") throw fail("unsupported PLY version '" + std::string(words[2]) + "'");
      if (words[1] == "ascii") {
        header.format = Format::kAscii;
      } else if (words[1] == "binary_little_endian") {
        header.format = Format::kBinaryLittleEndian;
      } else if (words[1] == "binary_big_endian") {
        throw fail("binary big-endian PLY is not supported (convert it to little-endian or ASCII)");
      } else {
        throw fail("unknown PLY format '" + std::string(words[1]) + "'");
      }
      have_format = true;
    } else if (keyword == "element") {
      if (!have_format) throw fail("'element' before the 'format' line");
      if (words.size() != 3) throw fail("expected 'element <name> <count>'");
      Element element;
      element.name = words[1];
      element.line = line_number;
      const auto [ptr, error] =
          std::from_chars(words[2].data(), words[2].data() + words[2].size(), element.count);
      if (error != std::errc() || ptr != words[2].data() + words[2].size())
        throw fail("element count '" + std::string(words[2]) + "' is not a non-negative integer");
      for (const Element& other : header.elements)
        if (other.name == element.name) throw fail("second element '" + element.name + "'");
      header.elements.push_back(std::move(element));
    } else if (keyword == "property") {
      if (header.elements.empty()) throw fail("'property' before any 'element'");
      Property property;
      auto type_of = [&](std::string_view name) {
        const std::optional<Type> type = parse_type(name);
        if (!type) throw fail("unknown property type '" + std::string(name) + "'");
        return *type;
      };
      if (words.size() == 5 && words[1] == "list") {
        property.is_list = true;
        property.count_type = type_of(words[2]);
        if (!is_integer(property.count_type)) throw fail("list count type must be an integer type");
        property.type = type_of(words[3]);
        property.name = words[4];
      } else if (words.size() == 3 && words[1] != "list") {
        property.type = type_of(words[1]);
        property.name = words[2];
      } else {
        throw fail(
            "expected 'property <type> <name>' or 'property list <count type> <type> <name>'");
      }
      Element& element = header.elements.back();
      if (element.find(property.name) >= 0)
        throw fail("second property '" + property.name + "' in element '" + element.name + "'");
      element.properties.push_back(std::move(property));
    } else {
      throw fail("unknown header keyword '" + std::string(keyword) + "'");
    }
  }
}

// ---------------------------------------------------------------------------------------------
// Data sources: both yield one scalar at a time as a double, so that one element reader serves
// binary and ASCII data.

class BinarySource {
 public:
  BinarySource(const std::string& file, std::string_view data) : file_(file), data_(data) {}

  double next(Type type, const char* element, std::size_t index) {
    const std::size_t size = size_of(type);
    if (data_.size() - pos_ < size)
      throw error("data ends early, in " + std::string(element) + " " + std::to_string(index));
    const char* p = data_.data() + pos_;
    pos_ += size;
    switch (type) {
      case Type::kInt8: return get_le<std::int8_t>(p);
      case Type::kUint8: return get_le<std::uint8_t>(p);
      case Type::kInt16: return get_le<std::int16_t>(p);
      case Type::kUint16: return get_le<std::uint16_t>(p);
      case Type::kInt32: return get_le<std::int32_t>(p);
      case Type::kUint32: return get_le<std::uint32_t>(p);
      case Type::kFloat32: return get_le<float>(p);
      case Type::kFloat64: return get_le<double>(p);
    }
    return 0.0;
  }

  // Each instance of an element takes at least this many bytes; refuses counts the file
  // cannot hold before anything is allocated for them.
  void require_room(const Element& element) const {
    std::size_t minimum = 0;
    for (const Property& p : element.properties)
      minimum += size_of(p.is_list ? p.count_type : p.type);
    if (minimum > 0 && element.count > (data_.size() - pos_) / minimum)
      throw ParseError(file_, element.line,
                       "element '" + element.name + "' has " + std::to_string(element.count) +
                           " entries, more than the file holds");
  }

  void finish() const {
    if (pos_ != data_.size())
      throw error(std::to_string(data_.size() - pos_) + " bytes of data after the last element");
  }

  ParseError error(const std::string& what) const { return ParseError(file_, what); }

 private:
  const std::string& file_;
  std::string_view data_;
  std::size_t pos_ = 0;
};

class AsciiSource {
 public:
  AsciiSource(const std::string& file, std::string_view data, int first_line)
      : file_(file), data_(data), line_(first_line) {}

  double next(Type type, const char* element, std::size_t index) {
    skip_space();
    if (pos_ == data_.size())
      throw error("data ends early, in " + std::string(element) + " " + std::to_string(index));
    const std::size_t start = pos_;
    while (pos_ < data_.size() && !is_space(data_[pos_])) ++pos_;
    const std::string_view token = data_.substr(start, pos_ - start);
    double value = 0.0;
    bool ok = false;
    if (is_integer(type)) {
      long long integer = 0;
      const auto [ptr, error] = std::from_chars(token.data(), token.data() + token.size(), integer);
      ok = error == std::errc() && ptr == token.data() + token.size() && fits(type, integer);
      value = static_cast<double>(integer);
    } else {
      const auto [ptr, error] = std::from_chars(token.data(), token.data() + token.size(), value);
      ok = error == std::errc() && ptr == token.data() + token.size();
    }
    if (!ok)
      throw error("'" + std::string(token) + "' in " + std::string(element) + " " +
                  std::to_string(index) + " is not a valid value of its type");
    return value;
  }

  // Each value takes at least one character and a separator; refuses counts the file cannot
  // hold before anything is allocated for them.
  void require_room(const Element& element) const {
    const std::size_t values = element.properties.size();
    if (values > 0 && element.count > (data_.size() - pos_ + 1) / (2 * values))
      throw ParseError(file_, element.line,
                       "element '" + element.name + "' has " + std::to_string(element.count) +
                           " entries, more than the file holds");
  }

  void finish() {
    skip_space();
    if (pos_ != data_.size()) throw error("data after the last element");
  }

  ParseError error(const std::string& what) const { return ParseError(file_, line_, what); }

 private:
  static bool is_space(char c) { return c == ' ' || c == '\t' || c == '\n' || c == '\r'; }

  static bool fits(Type type, long long v) {
    switch (type) {
      case Type::kInt8: return v >= -128 && v <= 127;
      case Type::kUint8: return v >= 0 && v <= 255;
      case Type::kInt16: return v >= -32768 && v <= 32767;
      case Type::kUint16: return v >= 0 && v <= 65535;
      case Type::kInt32:
        return v >= std::numeric_limits<std::int32_t>::min() &&
               v <= std::numeric_limits<std::int32_t>::max();
      case Type::kUint32: return v >= 0 && v <= std::numeric_limits<std::uint32_t>::max();
      default: return true;
    }
  }

  void skip_space() {
    while (pos_ < data_.size() && is_space(data_[pos_])) {
      if (data_[pos_] == '\n') ++line_;
      ++pos_;
    }
  }

  const std::string& file_;
  std::string_view data_;
  std::size_t pos_ = 0;
  int line_;
};

// ---------------------------------------------------------------------------------------------
// Elements

// What a vertex property becomes in the mesh.
enum class Role { kPosition, kNormal, kColor, kExtra, kSkip };

struct VertexLayout {
  std::vector<Role> roles;
  std::vector<int> slots;  // component (0-2) or index into vertex_properties
  bool has_normals = false;
  bool has_colors = false;
};

VertexLayout vertex_layout(const std::string& file, const Element& vertex, PlyMesh& mesh) {
  VertexLayout layout;
  const int xyz[3] = {vertex.find("x"), vertex.find("y"), vertex.find("z")};
  const int normal[3] = {vertex.find("nx"), vertex.find("ny"), vertex.find("nz")};
  const int rgb[3] = {vertex.find("red"), vertex.find("green"), vertex.find("blue")};
  auto all_scalar = [&](const int(&indices)[3]) {
    return std::all_of(std::begin(indices), std::end(indices), [&](int i) {
      return i >= 0 && !vertex.properties[static_cast<std::size_t>(i)].is_list;
    });
  };
  if (!all_scalar(xyz))
    throw ParseError(file, vertex.line, "element 'vertex' needs scalar properties x, y and z");
  layout.has_normals = all_scalar(normal);
  // 8-bit colours only; colours of other types are kept, unconverted, as extra properties.
  layout.has_colors = all_scalar(rgb) && std::all_of(std::begin(rgb), std::end(rgb), [&](int i) {
                        return vertex.properties[static_cast<std::size_t>(i)].type == Type::kUint8;
                      });
  layout.roles.assign(vertex.properties.size(), Role::kExtra);
  layout.slots.assign(vertex.properties.size(), 0);
  for (int c = 0; c < 3; ++c) {
    layout.roles[static_cast<std::size_t>(xyz[c])] = Role::kPosition;
    layout.slots[static_cast<std::size_t>(xyz[c])] = c;
    if (layout.has_normals) {
      layout.roles[static_cast<std::size_t>(normal[c])] = Role::kNormal;
      layout.slots[static_cast<std::size_t>(normal[c])] = c;
    }
    if (layout.has_colors) {
      layout.roles[static_cast<std::size_t>(rgb[c])] = Role::kColor;
      layout.slots[static_cast<std::size_t>(rgb[c])] = c;
    }
  }
  for (std::size_t i = 0; i < vertex.properties.size(); ++i) {
    if (layout.roles[i] != Role::kExtra) continue;
    if (vertex.properties[i].is_list) {
      layout.roles[i] = Role::kSkip;
      continue;
    }
    layout.slots[i] = static_cast<int>(mesh.vertex_properties.size());
    mesh.vertex_properties.emplace_back(vertex.properties[i].name, std::vector<float>{});
  }
  return layout;
}

// A list's length; negative counts (of a signed count type) are malformed.
template <typename Source>
std::size_t list_length(Source& source, const Property& property, const char* element,
                        std::size_t index) {
  const double count = source.next(property.count_type, element, index);
  if (count < 0)
    throw source.error("negative list length in " + std::string(element) + " " +
                       std::to_string(index));
  return static_cast<std::size_t>(count);
}

template <typename Source>
void skip_list(Source& source, const Property& property, const char* element, std::size_t index) {
  const std::size_t count = list_length(source, property, element, index);
  for (std::size_t k = 0; k < count; ++k) source.next(property.type, element, index);
}

template <typename Source>
void read_vertices(const std::string& file, Source& source, const Element& element, PlyMesh& mesh) {
  const VertexLayout layout = vertex_layout(file, element, mesh);
  source.require_room(element);
  mesh.positions.resize(element.count);
  if (layout.has_normals) mesh.normals.resize(element.count);
  if (layout.has_colors) mesh.colors.resize(element.count);
  for (auto& [name, values] : mesh.vertex_properties) values.resize(element.count);
  for (std::size_t v = 0; v < element.count; ++v) {
    for (std::size_t p = 0; p < element.properties.size(); ++p) {
      const Property& property = element.properties[p];
      if (layout.roles[p] == Role::kSkip) {
        skip_list(source, property, "vertex", v);
        continue;
      }
      const double value = source.next(property.type, "vertex", v);
      const int slot = layout.slots[p];
      switch (layout.roles[p]) {
        case Role::kPosition: mesh.positions[v][slot] = static_cast<float>(value); break;
        case Role::kNormal: mesh.normals[v][slot] = static_cast<float>(value); break;
        case Role::kColor: mesh.colors[v][slot] = static_cast<std::uint8_t>(value); break;
        case Role::kExtra:
          mesh.vertex_properties[static_cast<std::size_t>(slot)].second[v] =
              static_cast<float>(value);
          break;
        case Role::kSkip: break;
      }
    }
  }
}

template <typename Source>
void read_faces(const std::string& file, Source& source, const Element& element,
                std::size_t vertex_count, PlyMesh& mesh) {
  int indices = element.find("vertex_indices");
  if (indices < 0) indices = element.find("vertex_index");
  if (indices < 0 || !element.properties[static_cast<std::size_t>(indices)].is_list ||
      !is_integer(element.properties[static_cast<std::size_t>(indices)].type))
    throw ParseError(file, element.line,
                     "element 'face' needs an integer list property 'vertex_indices'");
  source.require_room(element);
  std::vector<int> polygon;
  for (std::size_t f = 0; f < element.count; ++f) {
    for (std::size_t p = 0; p < element.properties.size(); ++p) {
      const Property& property = element.properties[p];
      if (static_cast<int>(p) != indices) {
        if (property.is_list)
          skip_list(source, property, "face", f);
        else
          source.next(property.type, "face", f);
        continue;
      }
      const std::size_t count = list_length(source, property, "face", f);
      if (count < 3)
        throw source.error("face " + std::to_string(f) + " has " + std::to_string(count) +
                           " vertices; faces need at least 3");
      polygon.clear();
      for (std::size_t k = 0; k < count; ++k) {
        const double index = source.next(property.type, "face", f);
        if (index < 0 || index >= static_cast<double>(vertex_count) ||
            index > std::numeric_limits<int>::max())
          throw source.error("face " + std::to_string(f) + " names vertex " +
                             std::to_string(static_cast<std::int64_t>(index)) + ", but there are " +
                             std::to_string(vertex_count) + " vertices");
        polygon.push_back(static_cast<int>(index));
      }
      // Fan triangulation keeps the polygon's winding.
      for (std::size_t k = 1; k + 1 < polygon.size(); ++k)
        mesh.faces.emplace_back(polygon[0], polygon[k], polygon[k + 1]);
    }
  }
}

template <typename Source>
void skip_element(Source& source, const Element& element) {
  if (element.properties.empty()) return;  // holds no data, whatever its count
  source.require_room(element);
  for (std::size_t i = 0; i < element.count; ++i)
    for (const Property& property : element.properties) {
      if (property.is_list)
        skip_list(source, property, element.name.c_str(), i);
      else
        source.next(property.type, element.name.c_str(), i);
    }
}

template <typename Source>
PlyMesh read_body(const std::string& file, const Header& header, Source source) {
  const auto vertex = std::find_if(header.elements.begin(), header.elements.end(),
                                   [](const Element& e) { return e.name == "vertex"; });
  if (vertex == header.elements.end()) throw ParseError(file, "no 'vertex' element");
  PlyMesh mesh;
  for (const Element& element : header.elements) {
    if (element.name == "vertex")
      read_vertices(file, source, element, mesh);
    else if (element.name == "face")
      read_faces(file, source, element, vertex->count, mesh);
    else
      skip_element(source, element);
  }
  source.finish();
  return mesh;
}

bool is_reserved(const std::string& name) {
  static const char* const kReserved[] = {"x", "y", "z", "nx", "ny", "nz", "red", "green", "blue"};
  return std::any_of(std::begin(kReserved), std::end(kReserved),
                     [&](const char* r) { return name == r; });
}

}  // namespace

void PlyMesh::validate() const {
  const std::size_t n = positions.size();
  auto sized = [n](std::size_t size, const std::string& what) {
    require(size == 0 || size == n, "PlyMesh." + what + ": has " + std::to_string(size) +
                                        " entries for " + std::to_string(n) + " vertices");
  };
  sized(normals.size(), "normals");
  sized(colors.size(), "colors");
  for (std::size_t i = 0; i < vertex_properties.size(); ++i) {
    const auto& [name, values] = vertex_properties[i];
    const bool printable = !name.empty() && std::all_of(name.begin(), name.end(),
                                                        [](char c) { return c > ' ' && c < 127; });
    require(printable, "PlyMesh.vertex_properties[" + std::to_string(i) + "]: name '" + name +
                           "' must be non-empty printable ASCII without spaces");
    require(!is_reserved(name), "PlyMesh.vertex_properties[" + std::to_string(i) + "]: name '" +
                                    name + "' is reserved for positions, normals or colours");
    for (std::size_t j = 0; j < i; ++j)
      require(vertex_properties[j].first != name,
              "PlyMesh.vertex_properties: name '" + name + "' appears twice");
    require(values.size() == n, "PlyMesh.vertex_properties '" + name + "': has " +
                                    std::to_string(values.size()) + " values for " +
                                    std::to_string(n) + " vertices");
  }
  for (std::size_t f = 0; f < faces.size(); ++f)
    for (int k = 0; k < 3; ++k)
      require(faces[f][k] >= 0 && static_cast<std::size_t>(faces[f][k]) < n,
              "PlyMesh.faces[" + std::to_string(f) + "]: vertex index " +
                  std::to_string(faces[f][k]) + " out of range for " + std::to_string(n) +
                  " vertices");
}

void write_ply(const fs::path& path, const PlyMesh& mesh) {
  try {
    mesh.validate();
  } catch (const InvalidArgument& error) {
    throw InvalidArgument(path.string() + ": " + error.what());
  }
  const bool normals = !mesh.normals.empty();
  const bool colors = !mesh.colors.empty();
  std::ostringstream header;
  header << "ply\nformat binary_little_endian 1.0\ncomment libintrinsic " << kVersionString << "\n"
         << "element vertex " << mesh.positions.size() << "\n"
         << "property float x\nproperty float y\nproperty float z\n";
  if (normals) header << "property float nx\nproperty float ny\nproperty float nz\n";
  if (colors) header << "property uchar red\nproperty uchar green\nproperty uchar blue\n";
  for (const auto& [name, values] : mesh.vertex_properties)
    header << "property float " << name << "\n";
  // A point cloud has no face element at all.
  if (!mesh.faces.empty())
    header << "element face " << mesh.faces.size() << "\nproperty list uchar int vertex_indices\n";
  header << "end_header\n";

  std::string bytes = header.str();
  const std::size_t vertex_size =
      12 + (normals ? 12 : 0) + (colors ? 3 : 0) + 4 * mesh.vertex_properties.size();
  bytes.reserve(bytes.size() + vertex_size * mesh.positions.size() + 13 * mesh.faces.size());
  for (std::size_t v = 0; v < mesh.positions.size(); ++v) {
    for (int c = 0; c < 3; ++c) put_le(bytes, mesh.positions[v][c]);
    if (normals)
      for (int c = 0; c < 3; ++c) put_le(bytes, mesh.normals[v][c]);
    if (colors)
      for (int c = 0; c < 3; ++c) put_le(bytes, mesh.colors[v][c]);
    for (const auto& [name, values] : mesh.vertex_properties) put_le(bytes, values[v]);
  }
  for (const Eigen::Vector3i& face : mesh.faces) {
    put_le(bytes, std::uint8_t{3});
    for (int k = 0; k < 3; ++k) put_le(bytes, static_cast<std::int32_t>(face[k]));
  }

  write_atomically(path, [&](const fs::path& temporary) {
    std::ofstream out(temporary, std::ios::binary);
    out.write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
    out.close();
    if (!out) throw IoError(path.string() + ": cannot write PLY");
  });
}

PlyMesh read_ply(const fs::path& path) {
  const std::string file = path.string();
  if (!fs::is_regular_file(path)) throw IoError(file + ": no such file");
  std::ifstream in(path, std::ios::binary);
  if (!in) throw IoError(file + ": cannot open");
  const std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  if (in.bad()) throw IoError(file + ": cannot read");
  const Header header = parse_header(file, text);
  const std::string_view data = std::string_view(text).substr(header.data_offset);
  if (header.format == Format::kAscii)
    return read_body(file, header, AsciiSource(file, data, header.data_line));
  return read_body(file, header, BinarySource(file, data));
}

}  // namespace intrinsic::io
