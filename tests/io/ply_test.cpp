#include "intrinsic/io/ply.hpp"

#include <gtest/gtest.h>

#include <bit>
#include <cstring>
#include <fstream>
#include <iterator>

#include "intrinsic/core/error.hpp"
#include "support/test_support.hpp"

namespace intrinsic::io {
namespace {

namespace fs = std::filesystem;

static_assert(std::endian::native == std::endian::little,
              "the hand-made binary files below are assembled in the host's byte order");

std::string read_bytes(const fs::path& path) {
  std::ifstream in(path, std::ios::binary);
  return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

template <typename T>
void append(std::string& bytes, T value) {
  char raw[sizeof(T)];
  std::memcpy(raw, &value, sizeof(T));
  bytes.append(raw, sizeof(T));
}

template <typename T>
T at(const std::string& bytes, std::size_t offset) {
  T value;
  std::memcpy(&value, bytes.data() + offset, sizeof(T));
  return value;
}

// A tetrahedron with every kind of vertex data.
PlyMesh tetrahedron() {
  PlyMesh mesh;
  mesh.positions = {{0.0f, 0.0f, 0.0f}, {1.0f, 0.0f, 0.0f}, {0.0f, 1.0f, 0.0f}, {0.0f, 0.0f, 1.5f}};
  mesh.normals = {{-0.57735f, -0.57735f, -0.57735f}, {1, 0, 0}, {0, 1, 0}, {0, 0, 1}};
  mesh.colors = {Color8(255, 0, 0), Color8(0, 255, 0), Color8(0, 0, 255), Color8(12, 34, 56)};
  mesh.vertex_properties = {{"albedo_r", {0.1f, 0.2f, 0.3f, 0.4f}},
                            {"weight", {1e-8f, -2.5f, 3e7f, 0.0f}}};
  mesh.faces = {{0, 2, 1}, {0, 1, 3}, {0, 3, 2}, {1, 2, 3}};
  return mesh;
}

void expect_same(const PlyMesh& a, const PlyMesh& b) {
  EXPECT_EQ(a.positions, b.positions);
  EXPECT_EQ(a.normals, b.normals);
  EXPECT_EQ(a.colors, b.colors);
  EXPECT_EQ(a.vertex_properties, b.vertex_properties);
  EXPECT_EQ(a.faces, b.faces);
}

TEST(Ply, BinaryRoundTripKeepsEveryPropertyKind) {
  test::TempDir dir;
  const PlyMesh mesh = tetrahedron();
  write_ply(dir / "t.ply", mesh);
  expect_same(read_ply(dir / "t.ply"), mesh);
}

TEST(Ply, BinaryLayoutIsStandardLittleEndian) {
  test::TempDir dir;
  const PlyMesh mesh = tetrahedron();
  write_ply(dir / "t.ply", mesh);
  const std::string bytes = read_bytes(dir / "t.ply");
  const std::string end = "end_header\n";
  const std::size_t body = bytes.find(end) + end.size();
  const std::string header = bytes.substr(0, body);
  // The header, less its comment line.
  std::string without_comment;
  std::size_t pos = 0;
  while (pos < header.size()) {
    const std::size_t next = header.find('\n', pos) + 1;
    if (header.compare(pos, 8, "comment ") != 0) without_comment += header.substr(pos, next - pos);
    pos = next;
  }
  EXPECT_EQ(without_comment,
            "ply\nformat binary_little_endian 1.0\nelement vertex 4\n"
            "property float x\nproperty float y\nproperty float z\n"
            "property float nx\nproperty float ny\nproperty float nz\n"
            "property uchar red\nproperty uchar green\nproperty uchar blue\n"
            "property float albedo_r\nproperty float weight\n"
            "element face 4\nproperty list uchar int vertex_indices\nend_header\n");
  // 4 vertices of 6 floats, 3 bytes and 2 floats; 4 faces of 1 + 3 × 4 bytes.
  constexpr std::size_t kVertex = 6 * 4 + 3 + 2 * 4;
  ASSERT_EQ(bytes.size(), body + 4 * kVertex + 4 * 13);
  const std::size_t v3 = body + 3 * kVertex;
  EXPECT_EQ(at<float>(bytes, v3 + 8), 1.5f);                  // z
  EXPECT_EQ(at<float>(bytes, v3 + 20), 1.0f);                 // nz
  EXPECT_EQ(static_cast<unsigned char>(bytes[v3 + 24]), 12);  // red
  EXPECT_EQ(static_cast<unsigned char>(bytes[v3 + 26]), 56);  // blue
  EXPECT_EQ(at<float>(bytes, v3 + 27), 0.4f);                 // albedo_r
  const std::size_t f3 = body + 4 * kVertex + 3 * 13;
  EXPECT_EQ(static_cast<unsigned char>(bytes[f3]), 3);
  EXPECT_EQ(at<std::int32_t>(bytes, f3 + 1), 1);
  EXPECT_EQ(at<std::int32_t>(bytes, f3 + 9), 3);
}

TEST(Ply, PointCloudHasNoFaceElementAndOnlyItsArrays) {
  test::TempDir dir;
  PlyMesh cloud;
  cloud.positions = {{1, 2, 3}, {4, 5, 6}};
  write_ply(dir / "c.ply", cloud);
  EXPECT_EQ(read_bytes(dir / "c.ply").find("element face"), std::string::npos);
  const PlyMesh back = read_ply(dir / "c.ply");
  expect_same(back, cloud);
}

TEST(Ply, ReadsHandWrittenAscii) {
  test::TempDir dir;
  // CRLF line ends, comments, a double property, a skipped vertex list, an extra element, a
  // quad (fan-triangulated) and a face property before the indices.
  test::write_text(
      dir / "a.ply",
      "ply\r\nformat ascii 1.0\r\ncomment made by hand\r\n"
      "element vertex 4\r\nproperty float x\r\nproperty float y\r\nproperty float z\r\n"
      "property uchar red\r\nproperty uchar green\r\nproperty uchar blue\r\n"
      "property double confidence\r\nproperty list uchar int tags\r\n"
      "element face 2\r\nproperty uchar flags\r\nproperty list uchar uint vertex_index\r\n"
      "element edge 1\r\nproperty int vertex1\r\nproperty int vertex2\r\n"
      "end_header\r\n"
      "0 0 0 255 128 0 0.25 0\r\n"
      "1 0 0 1 2 3 0.5 2 7 8\r\n"
      "1 1 0 4 5 6 -1e-3 1 9\r\n"
      "0 1 -2.5 7 8 9 1e3 0\r\n"
      "0 4 0 1 2 3\r\n"
      "1 3 0 2 1\r\n"
      "0 1\r\n");
  const PlyMesh mesh = read_ply(dir / "a.ply");
  ASSERT_EQ(mesh.positions.size(), 4u);
  EXPECT_EQ(mesh.positions[3], Eigen::Vector3f(0, 1, -2.5f));
  EXPECT_TRUE(mesh.normals.empty());
  ASSERT_EQ(mesh.colors.size(), 4u);
  EXPECT_EQ(mesh.colors[0], Color8(255, 128, 0));
  EXPECT_EQ(mesh.colors[2], Color8(4, 5, 6));
  ASSERT_EQ(mesh.vertex_properties.size(), 1u);
  EXPECT_EQ(mesh.vertex_properties[0].first, "confidence");
  EXPECT_EQ(mesh.vertex_properties[0].second, (std::vector<float>{0.25f, 0.5f, -1e-3f, 1e3f}));
  EXPECT_EQ(mesh.faces, (std::vector<Eigen::Vector3i>{{0, 1, 2}, {0, 2, 3}, {0, 2, 1}}));
}

TEST(Ply, ReadsColmapFusedLayout) {
  test::TempDir dir;
  // COLMAP's fused.ply: float x y z nx ny nz, uchar red green blue, binary little-endian.
  std::string bytes =
      "ply\nformat binary_little_endian 1.0\nelement vertex 2\n"
      "property float x\nproperty float y\nproperty float z\n"
      "property float nx\nproperty float ny\nproperty float nz\n"
      "property uchar red\nproperty uchar green\nproperty uchar blue\nend_header\n";
  for (float v : {0.5f, -1.0f, 2.0f, 0.0f, 0.6f, 0.8f}) append(bytes, v);
  for (std::uint8_t v : {10, 20, 30}) append(bytes, v);
  for (float v : {3.0f, 4.0f, 5.0f, 1.0f, 0.0f, 0.0f}) append(bytes, v);
  for (std::uint8_t v : {200, 210, 220}) append(bytes, v);
  test::write_text(dir / "fused.ply", bytes);
  const PlyMesh cloud = read_ply(dir / "fused.ply");
  ASSERT_EQ(cloud.positions.size(), 2u);
  EXPECT_EQ(cloud.positions[0], Eigen::Vector3f(0.5f, -1.0f, 2.0f));
  EXPECT_EQ(cloud.normals[0], Eigen::Vector3f(0.0f, 0.6f, 0.8f));
  EXPECT_EQ(cloud.colors[1], Color8(200, 210, 220));
  EXPECT_TRUE(cloud.vertex_properties.empty());
  EXPECT_TRUE(cloud.faces.empty());
}

TEST(Ply, DoubleBinaryPropertiesAndFloatColoursAreKept) {
  test::TempDir dir;
  // Float colours are not 8-bit colours: they stay extra properties, unconverted.
  std::string bytes =
      "ply\nformat binary_little_endian 1.0\nelement vertex 1\n"
      "property double x\nproperty double y\nproperty double z\n"
      "property float red\nproperty float green\nproperty float blue\nend_header\n";
  for (double v : {1.25, 2.5, -3.75}) append(bytes, v);
  for (float v : {0.5f, 0.25f, 1.0f}) append(bytes, v);
  test::write_text(dir / "d.ply", bytes);
  const PlyMesh cloud = read_ply(dir / "d.ply");
  EXPECT_EQ(cloud.positions[0], Eigen::Vector3f(1.25f, 2.5f, -3.75f));
  EXPECT_TRUE(cloud.colors.empty());
  ASSERT_EQ(cloud.vertex_properties.size(), 3u);
  EXPECT_EQ(cloud.vertex_properties[1],
            (std::pair<std::string, std::vector<float>>{"green", {0.25f}}));
}

void expect_parse_error(const fs::path& path, const std::string& needle) {
  try {
    read_ply(path);
    ADD_FAILURE() << path << ": expected ParseError containing '" << needle << "'";
  } catch (const ParseError& error) {
    const std::string what = error.what();
    EXPECT_NE(what.find(path.string()), std::string::npos) << what;
    EXPECT_NE(what.find(needle), std::string::npos) << what;
  }
}

TEST(Ply, MalformedHeadersAreRejected) {
  test::TempDir dir;
  const std::string vertex_xyz =
      "element vertex 1\nproperty float x\nproperty float y\nproperty float z\n";
  const std::pair<std::string, std::string> cases[] = {
      {"PLY\nformat ascii 1.0\nend_header\n", "first line"},
      {"ply\n" + vertex_xyz + "end_header\n0 0 0\n", "before the 'format' line"},
      {"ply\nformat binary_big_endian 1.0\n" + vertex_xyz + "end_header\n", "big-endian"},
      {"ply\nformat binary_middle_endian 1.0\n" + vertex_xyz + "end_header\n",
       "unknown PLY format"},
      {"ply\nformat ascii 2.0\n" + vertex_xyz + "end_header\n", "version"},
      {"ply\nformat ascii 1.0\nproperty float x\nend_header\n", "before any 'element'"},
      {"ply\nformat ascii 1.0\nelement vertex 1\nproperty float3 x\nend_header\n",
       "unknown property type"},
      {"ply\nformat ascii 1.0\nelement vertex -3\nend_header\n", "element count"},
      {"ply\nformat ascii 1.0\n" + vertex_xyz + "property float x\nend_header\n",
       "second property"},
      {"ply\nformat ascii 1.0\n" + vertex_xyz + "elemnt face 0\nend_header\n",
       "unknown header keyword"},
      {"ply\nformat ascii 1.0\n" + vertex_xyz, "without 'end_header'"},
      {"ply\nformat ascii 1.0\nelement vertex 1\nproperty float x\nproperty float y\nend_header\n0 "
       "0\n",
       "x, y and z"},
      {"ply\nformat ascii 1.0\nelement face 0\nproperty list uchar int "
       "vertex_indices\nend_header\n",
       "no 'vertex' element"},
      {"ply\nformat ascii 1.0\n" + vertex_xyz +
           "element face 1\nproperty list uchar float vertex_indices\nend_header\n0 0 0\n3 0 0 0\n",
       "integer list property"},
  };
  int i = 0;
  for (const auto& [text, needle] : cases) {
    const fs::path path = dir / ("h" + std::to_string(i++) + ".ply");
    test::write_text(path, text);
    expect_parse_error(path, needle);
  }
  EXPECT_THROW(read_ply(dir / "absent.ply"), IoError);
}

TEST(Ply, MalformedAsciiDataIsRejectedWithTheLine) {
  test::TempDir dir;
  const std::string header =
      "ply\nformat ascii 1.0\nelement vertex 2\nproperty float x\nproperty float y\nproperty float "
      "z\n"
      "property uchar red\nelement face 1\nproperty list uchar int vertex_indices\nend_header\n";
  const std::pair<std::string, std::string> cases[] = {
      {"0 0 0 1\n1 1 1 2\n", ":13: data ends early, in face 0"},
      {"0 0 0 1\n1 oops 1 2\n3 0 1 1\n", ":12: 'oops' in vertex 1"},
      {"0 0 0 300\n1 1 1 2\n3 0 1 1\n", ":11: '300' in vertex 0"},
      {"0 0 0 1\n1 1 1 2\n3 0 1 2\n", "face 0 names vertex 2, but there are 2 vertices"},
      {"0 0 0 1\n1 1 1 2\n2 0 1\n", "face 0 has 2 vertices"},
      {"0 0 0 1\n1 1 1 2\n3 0 1 1\n7\n", ":14: data after the last element"},
  };
  int i = 0;
  for (const auto& [body, needle] : cases) {
    const fs::path path = dir / ("d" + std::to_string(i++) + ".ply");
    test::write_text(path, header + body);
    expect_parse_error(path, needle);
  }
}

TEST(Ply, TruncatedOrPaddedBinaryIsRejected) {
  test::TempDir dir;
  write_ply(dir / "t.ply", tetrahedron());
  const std::string bytes = read_bytes(dir / "t.ply");
  test::write_text(dir / "short.ply", bytes.substr(0, bytes.size() - 5));
  expect_parse_error(dir / "short.ply", "data ends early, in face 3");
  test::write_text(dir / "long.ply", bytes + "xy");
  expect_parse_error(dir / "long.ply", "2 bytes of data after the last element");
  // A count far beyond the data is refused before anything is allocated for it.
  std::string huge = bytes;
  huge.replace(huge.find("element vertex 4"), 16, "element vertex 400000000000");
  test::write_text(dir / "huge.ply", huge);
  expect_parse_error(dir / "huge.ply", "more than the file holds");
}

TEST(Ply, InvalidMeshesAreNotWritten) {
  test::TempDir dir;
  const std::pair<std::string, void (*)(PlyMesh&)> cases[] = {
      {"PlyMesh.normals", [](PlyMesh& m) { m.normals.pop_back(); }},
      {"PlyMesh.colors", [](PlyMesh& m) { m.colors.emplace_back(0, 0, 0); }},
      {"PlyMesh.faces[2]", [](PlyMesh& m) { m.faces[2][1] = 4; }},
      {"PlyMesh.faces[0]", [](PlyMesh& m) { m.faces[0][0] = -1; }},
      {"'albedo_r': has 3", [](PlyMesh& m) { m.vertex_properties[0].second.pop_back(); }},
      {"reserved", [](PlyMesh& m) { m.vertex_properties[0].first = "red"; }},
      {"appears twice", [](PlyMesh& m) { m.vertex_properties[1].first = "albedo_r"; }},
      {"without spaces", [](PlyMesh& m) { m.vertex_properties[1].first = "my weight"; }},
  };
  for (const auto& [needle, spoil] : cases) {
    PlyMesh mesh = tetrahedron();
    spoil(mesh);
    try {
      write_ply(dir / "bad.ply", mesh);
      ADD_FAILURE() << needle << ": expected InvalidArgument";
    } catch (const InvalidArgument& error) {
      EXPECT_NE(std::string(error.what()).find(needle), std::string::npos) << error.what();
    }
    EXPECT_FALSE(fs::exists(dir / "bad.ply"));
  }
}

}  // namespace
}  // namespace intrinsic::io
