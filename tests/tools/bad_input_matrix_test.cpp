// The bad-input matrix (docs/bad-input.md): the five tools, run as a user runs them, on broken
// inputs. One row a case: the tool, how its input is made, the arguments and the substring that
// stderr must hold. A failing case must exit non-zero with "error: " naming the file (and the
// field or line) and leave its folder as it was (no output, no partial or temporary file); the few
// whose right answer is a success, or a skipped frame, say so in their row.
//
// Every case runs in a folder of its own holding copies of the shared inputs it needs (rendered
// once by intrinsic-synth), so arguments and messages use short relative paths. The cases run a
// few at a time: the tools' start-up dominates.
#include <gtest/gtest.h>
#include <sys/wait.h>

#include <algorithm>
#include <atomic>
#include <cstdint>
#include <cstdlib>
#include <filesystem>
#include <functional>
#include <limits>
#include <map>
#include <memory>
#include <set>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "intrinsic/io/colmap.hpp"
#include "intrinsic/io/image_io.hpp"
#include "intrinsic/io/layers.hpp"
#include "intrinsic/io/rgbd_sequence.hpp"
#include "support/test_support.hpp"

namespace intrinsic {
namespace {

namespace fs = std::filesystem;

// ---------------------------------------------------------------------------------------------
// Shared inputs

// The sequence's frames (intrinsic-synth names them by time stamp).
const std::string kF0 = "1700000000.000000";
const std::string kF1 = "1700000000.033333";
const std::string kF2 = "1700000000.066667";

struct Shared {
  test::TempDir dir;
  std::size_t points = 0;        // 3D points of the collection's model
  std::uintmax_t exr_bytes = 0;  // intrinsic-image --method constant --no-previews on img.png
  int ulimit_block = 512;        // bytes per block of the shell's `ulimit -f`
};

std::string shell_quote(const std::string& text) {
  std::string quoted = "'";
  for (const char c : text) quoted += c == '\'' ? std::string("'\\''") : std::string(1, c);
  return quoted + "'";
}

void run_or_throw(const std::string& command) {
  if (std::system(command.c_str()) != 0) throw std::runtime_error("setup command failed: " + command);
}

// A little-endian binary COLMAP model of `model` (lib/io/colmap_binary.cpp's layout).
class BinaryWriter {
 public:
  template <typename T>
  void put(T value) {
    const auto* p = reinterpret_cast<const char*>(&value);
    bytes_.append(p, sizeof(T));
  }
  void put_string(const std::string& text) { bytes_.append(text.c_str(), text.size() + 1); }
  void save(const fs::path& path) const { test::write_text(path, bytes_); }

 private:
  std::string bytes_;
};

void write_colmap_binary(const fs::path& folder, const io::ColmapModel& model) {
  BinaryWriter cameras;
  cameras.put<std::uint64_t>(model.cameras.size());
  for (const auto& [id, camera] : model.cameras) {
    cameras.put<std::uint32_t>(id);
    cameras.put<std::int32_t>(static_cast<std::int32_t>(camera.model));
    cameras.put<std::uint64_t>(static_cast<std::uint64_t>(camera.width));
    cameras.put<std::uint64_t>(static_cast<std::uint64_t>(camera.height));
    for (const double p : camera.params) cameras.put<double>(p);
  }
  cameras.save(folder / "cameras.bin");
  BinaryWriter images;
  images.put<std::uint64_t>(model.images.size());
  for (const std::uint32_t id : model.ordered_image_ids()) {
    const io::ColmapImage& image = model.images.at(id);
    const Eigen::Quaterniond q(image.camera_from_world.rotation());
    images.put<std::uint32_t>(id);
    for (const double v : {q.w(), q.x(), q.y(), q.z()}) images.put<double>(v);
    for (int k = 0; k < 3; ++k) images.put<double>(image.camera_from_world.translation()[k]);
    images.put<std::uint32_t>(image.camera_id);
    images.put_string(image.name);
    images.put<std::uint64_t>(image.points2d.size());
    for (const io::ColmapPoint2D& point : image.points2d) {
      images.put<double>(point.xy.x());
      images.put<double>(point.xy.y());
      images.put<std::uint64_t>(point.point3d_id < 0 ? UINT64_MAX : static_cast<std::uint64_t>(point.point3d_id));
    }
  }
  images.save(folder / "images.bin");
  BinaryWriter points;
  points.put<std::uint64_t>(model.points.size());
  for (const auto& [id, point] : model.points) {
    points.put<std::uint64_t>(id);
    for (int k = 0; k < 3; ++k) points.put<double>(point.xyz[k]);
    for (int k = 0; k < 3; ++k) points.put<std::uint8_t>(point.color[k]);
    points.put<double>(point.error);
    points.put<std::uint64_t>(point.track.size());
    for (const io::ColmapTrackElement& element : point.track) {
      points.put<std::uint32_t>(element.image_id);
      points.put<std::uint32_t>(element.point2d_index);
    }
  }
  points.save(folder / "points3D.bin");
}

// Rendered once for the whole matrix: seq/ (3 frames of 32x24, TUM layout), col/ (3 photos of
// 48x36 with their exact text model) and col-bin/ (the same model, binary), img.png (32x24),
// eval/ (a layers EXR and its ground truth), pred/ (a layers EXR per frame of seq/).
const Shared& shared() {
  static const std::unique_ptr<Shared> instance = [] {
    auto s = std::make_unique<Shared>();
    const fs::path& root = s->dir.path();
    const std::string synth = shell_quote(INTRINSIC_SYNTH_TOOL);
    run_or_throw(synth + " rgbd -o " + shell_quote((root / "seq").string()) +
                 " --frames 3 --size 32x24 --threads 1 > /dev/null 2>&1");
    run_or_throw(synth + " collection -o " + shell_quote((root / "col").string()) +
                 " --views 3 --size 48x36 --points-per-view 100 --threads 1 > /dev/null 2>&1");
    const io::ColmapModel model = io::read_colmap_model(root / "col" / "sparse");
    s->points = model.points.size();
    fs::create_directories(root / "col-bin" / "sparse");
    fs::copy(root / "col" / "images", root / "col-bin" / "images");
    write_colmap_binary(root / "col-bin" / "sparse", model);

    fs::copy_file(root / "seq" / "rgb" / (kF0 + ".png"), root / "img.png");
    io::IntrinsicLayers layers;
    layers.input = io::read_rgb(root / "img.png");
    layers.albedo = io::read_rgb(root / "seq" / "albedo" / (kF0 + ".exr"));
    layers.shading = io::read_rgb(root / "seq" / "shading" / (kF0 + ".exr"));
    io::write_layers(root / "eval" / "pred.exr", layers);
    io::write_exr(root / "eval" / "albedo.exr", layers.albedo);
    io::write_exr(root / "eval" / "shading.exr", layers.shading);
    for (const std::string& frame : {kF0, kF1, kF2}) io::write_layers(root / "pred" / (frame + ".exr"), layers);

    // The size of a whole single-image result, for the case whose file size limit falls in its
    // last block.
    run_or_throw(shell_quote(INTRINSIC_IMAGE_TOOL) + " " + shell_quote((root / "img.png").string()) + " -o " +
                 shell_quote((root / "reference.exr").string()) +
                 " --method constant --no-previews --threads 1 > /dev/null 2>&1");
    s->exr_bytes = fs::file_size(root / "reference.exr");
    // dash counts `ulimit -f` in 512-byte blocks, bash in 1024-byte ones.
    std::system(("cd " + shell_quote(root.string()) +
                 " && (ulimit -f 1; head -c 4096 /dev/zero > ulimit-probe) > /dev/null 2>&1")
                    .c_str());
    s->ulimit_block = static_cast<int>(fs::file_size(root / "ulimit-probe"));
    return s;
  }();
  return *instance;
}

// ---------------------------------------------------------------------------------------------
// Making inputs

// A case's folder while its input is made; `vars` fill {name} placeholders of its arguments and
// expected message.
struct Case {
  fs::path dir;
  std::map<std::string, std::string> vars;
  fs::path operator/(const std::string& name) const { return dir / name; }
};

// Copies a shared input (seq, col, col-bin, img.png, eval, pred) into the case's folder.
void copy_in(const Case& c, const std::string& name) {
  fs::copy(shared().dir / name, c / name, fs::copy_options::recursive);
}

void truncate_to(const fs::path& path, std::uintmax_t bytes) { fs::resize_file(path, bytes); }

// Deterministic bytes that are no image format.
void write_garbage(const fs::path& path, std::size_t bytes) {
  std::string text(bytes, '\0');
  std::uint32_t state = 12345;
  for (char& c : text) {
    state = state * 1664525u + 1013904223u;
    c = static_cast<char>(state >> 24);
  }
  test::write_text(path, text);
}

// The file's lines; the callback edits them; written back with '\n'.
void edit_lines(const fs::path& path, const std::function<void(std::vector<std::string>&)>& edit) {
  std::vector<std::string> lines;
  std::istringstream in(test::read_text(path));
  for (std::string line; std::getline(in, line);) lines.push_back(line);
  edit(lines);
  std::string text;
  for (const std::string& line : lines) text += line + "\n";
  test::write_text(path, text);
}

// The index of the first line that starts with `prefix`.
std::size_t line_starting(const std::vector<std::string>& lines, const std::string& prefix) {
  for (std::size_t i = 0; i < lines.size(); ++i)
    if (lines[i].rfind(prefix, 0) == 0) return i;
  throw std::runtime_error("no line starts with " + prefix);
}

// A PNG whose header says 0x0 pixels (no encoder writes one).
void write_zero_size_png(const fs::path& path) {
  const auto crc32 = [](const std::string& bytes) {
    std::uint32_t crc = 0xFFFFFFFFu;
    for (const char byte : bytes) {
      crc ^= static_cast<std::uint8_t>(byte);
      for (int k = 0; k < 8; ++k) crc = (crc >> 1) ^ (0xEDB88320u & (0u - (crc & 1u)));
    }
    return ~crc;
  };
  const auto be32 = [](std::uint32_t v) {
    return std::string{static_cast<char>(v >> 24), static_cast<char>(v >> 16), static_cast<char>(v >> 8),
                       static_cast<char>(v)};
  };
  const auto chunk = [&](const std::string& type, const std::string& data) {
    return be32(static_cast<std::uint32_t>(data.size())) + type + data + be32(crc32(type + data));
  };
  const std::string header = be32(0) + be32(0) + std::string{8, 2, 0, 0, 0};  // 8-bit RGB
  test::write_text(path, std::string("\x89PNG\r\n\x1a\n", 8) + chunk("IHDR", header) + chunk("IEND", ""));
}

ImageF test_image(int width, int height, int channels) {
  ImageF image(width, height, channels);
  for (int y = 0; y < height; ++y)
    for (int x = 0; x < width; ++x)
      for (int c = 0; c < channels; ++c) image(x, y, c) = static_cast<float>((x * 3 + y * 5 + c * 7) % 11) / 10.0f;
  return image;
}

// Rewrites a depth PNG of the case's sequence with every value `raw` and `channels` channels.
void fill_depth(const Case& c, const std::string& frame, std::uint16_t raw, int channels = 1) {
  io::write_png_u16(c / ("seq/depth/" + frame + ".png"), ImageU16(32, 24, channels, raw));
}

void resize_colour(const Case& c, const std::string& file, int width, int height) {
  io::write_png(c / file, test_image(width, height, 3));
}

// Sets {blocks} to a `ulimit -f` of `bytes` whatever the shell's block size.
void file_size_limit(Case& c, std::uintmax_t bytes) {
  c.vars["blocks"] = std::to_string(bytes / static_cast<std::uintmax_t>(shared().ulimit_block));
}

// ---------------------------------------------------------------------------------------------
// The table

enum class Outcome {
  kError,    // non-zero exit, "error: " + the message, the folder unchanged
  kSuccess,  // exit 0, the outputs exist
  kSkipped,  // exit 1 (a frame skipped), the message (the warning), the outputs exist
};

struct Row {
  std::string name;
  std::string tool;   // image, rgbd, collection, eval, synth
  std::string input;  // how the input is made, in words (docs/bad-input.md)
  std::function<void(Case&)> make;
  std::string args;     // run in the case's folder; may start with shell text such as `ulimit -f N;`
  std::string message;  // stderr must contain it (with {var}s filled in)
  Outcome outcome = Outcome::kError;
  std::vector<std::string> outputs = {};  // kSuccess, kSkipped: paths that must exist
  // kSuccess: a further check of the outputs and stdout; returns "" or what is wrong.
  std::function<std::string(const Case&, const std::string& out)> check = {};
};

std::string tool_path(const std::string& tool) {
  if (tool == "image") return INTRINSIC_IMAGE_TOOL;
  if (tool == "rgbd") return INTRINSIC_RGBD_TOOL;
  if (tool == "collection") return INTRINSIC_COLLECTION_TOOL;
  if (tool == "eval") return INTRINSIC_EVAL_TOOL;
  if (tool == "synth") return INTRINSIC_SYNTH_TOOL;
  throw std::runtime_error("unknown tool " + tool);
}

// Whether the trajectory's time stamps ascend.
std::string trajectory_in_time_order(const Case& c, const std::string&) {
  const std::vector<TumPose> poses = io::read_tum_trajectory(c / "out/trajectory.txt");
  if (poses.size() != 3) return "trajectory has " + std::to_string(poses.size()) + " poses, expected 3";
  for (std::size_t i = 1; i < poses.size(); ++i)
    if (!(poses[i - 1].timestamp < poses[i].timestamp)) return "trajectory not in time order";
  return "";
}

const std::string kCol = "--model col/sparse --images col/images -o out --threads 1";
const std::string kColBin = "--model col-bin/sparse --images col-bin/images -o out --threads 1";
const std::string kEval = "image --pred eval/pred.exr --albedo eval/albedo.exr --shading eval/shading.exr";
const std::string kTemporal = "temporal --pred pred --sequence seq";

std::string rgbd(const std::string& more) { return "seq -o out --voxel-size 0.04 --threads 1 " + more; }

std::vector<Row> matrix_rows() {
  const auto seq = [](Case& c) { copy_in(c, "seq"); };
  const auto img = [](Case& c) { copy_in(c, "img.png"); };
  const auto col = [](Case& c) { copy_in(c, "col"); };
  const auto col_bin = [](Case& c) { copy_in(c, "col-bin"); };
  const auto eval = [](Case& c) { copy_in(c, "eval"); };
  const auto temporal = [](Case& c) {
    copy_in(c, "seq");
    copy_in(c, "pred");
  };
  const auto afile = [](const Case& c) { test::write_text(c / "afile", "a regular file\n"); };
  std::vector<Row> rows = {
      // ---- intrinsic-image ----------------------------------------------------------------
      {"image_png_control", "image", "a whole 32x24 PNG", img, "img.png -o out.exr --threads 1", "", Outcome::kSuccess,
       {"out.exr", "out.albedo.png", "out.shading.png", "out.input.png"}},
      {"image_png_truncated", "image", "a PNG cut to half its bytes",
       [](Case& c) {
         copy_in(c, "img.png");
         truncate_to(c / "img.png", fs::file_size(c / "img.png") / 2);
       },
       "img.png -o out.exr", "error: img.png: cannot decode image"},
      {"image_png_header_only", "image", "a PNG cut to its first 60 bytes (signature and header)",
       [](Case& c) {
         copy_in(c, "img.png");
         truncate_to(c / "img.png", 60);
       },
       "img.png -o out.exr", "error: img.png: cannot read image"},
      {"image_png_garbage", "image", "2000 random bytes named .png", [](Case& c) { write_garbage(c / "in.png", 2000); },
       "in.png -o out.exr", "error: in.png: cannot read image: Not a PNG file"},
      {"image_png_0x0", "image", "a PNG whose header says 0x0", [](Case& c) { write_zero_size_png(c / "in.png"); },
       "in.png -o out.exr", "error: in.png: cannot read image"},
      {"image_png_1x1", "image", "a 1x1 PNG (success: one pixel decomposes)",
       [](Case& c) { io::write_png(c / "in.png", ImageF(1, 1, 3, 0.5f)); }, "in.png -o out.exr --threads 1", "",
       Outcome::kSuccess, {"out.exr", "out.albedo.png"}},
      {"image_png_grey_alpha", "image", "a 2-channel (grey + alpha) PNG (success: grey is repeated to RGB)",
       [](Case& c) { io::write_png(c / "in.png", test_image(8, 6, 2)); }, "in.png -o out.exr --threads 1", "",
       Outcome::kSuccess, {"out.exr"}},
      {"image_jpeg_truncated", "image", "a 64x48 JPEG cut to half its bytes",
       [](Case& c) {
         io::write_png(c / "in.jpg", test_image(64, 48, 3));
         truncate_to(c / "in.jpg", fs::file_size(c / "in.jpg") / 2);
       },
       "in.jpg -o out.exr", "error: in.jpg: cannot "},
      {"image_jpeg_garbage", "image", "2000 random bytes named .jpg", [](Case& c) { write_garbage(c / "in.jpg", 2000); },
       "in.jpg -o out.exr", "error: in.jpg: cannot read image"},
      {"image_exr_truncated", "image", "an EXR without its last 50 bytes",
       [](Case& c) {
         io::write_exr(c / "in.exr", test_image(32, 24, 3));
         truncate_to(c / "in.exr", fs::file_size(c / "in.exr") - 50);
       },
       "in.exr -o out.exr", "error: in.exr: cannot decode image"},
      {"image_exr_garbage", "image", "2000 random bytes named .exr", [](Case& c) { write_garbage(c / "in.exr", 2000); },
       "in.exr -o out.exr", "error: in.exr: cannot read image"},
      {"image_exr_5_channels", "image", "a 5-channel EXR",
       [](Case& c) { io::write_exr(c / "in.exr", test_image(8, 6, 5)); }, "in.exr -o out.exr",
       "error: in.exr: expected 1 to 4 channels, found 5"},
      {"image_strokes_bad_json", "image", "a stroke file with a trailing comma on line 2",
       [](Case& c) {
         copy_in(c, "img.png");
         test::write_text(c / "strokes.json",
                          "{\"version\": 1, \"strokes\": [\n  {\"type\": \"constant_shading\", \"points\": [[1, 2]],}\n]}\n");
       },
       "img.png -o out.exr --strokes strokes.json", "error: strokes.json:2: invalid JSON"},
      {"image_strokes_bad_radius", "image", "a stroke with radius_px -1",
       [](Case& c) {
         copy_in(c, "img.png");
         test::write_text(c / "strokes.json",
                          R"({"strokes": [{"type": "constant_shading", "radius_px": -1, "points": [[1, 2]]}]})");
       },
       "img.png -o out.exr --strokes strokes.json", "error: strokes.json: strokes[0].radius_px: must be a finite number > 0"},
      {"image_strokes_unknown_type", "image", "a stroke of type \"shade\"",
       [](Case& c) {
         copy_in(c, "img.png");
         test::write_text(c / "strokes.json", R"({"strokes": [{"type": "shade", "points": [[1, 2]]}]})");
       },
       "img.png -o out.exr --strokes strokes.json", "error: strokes.json: strokes[0].type: unknown type \"shade\""},
      {"image_scribbles_white", "image", "a scribble mask of white pixels",
       [](Case& c) {
         copy_in(c, "img.png");
         io::write_png(c / "scribbles.png", ImageF(32, 24, 3, 1.0f));
       },
       "img.png -o out.exr --scribbles scribbles.png", "error: scribbles.png: pixel (0, 0) has colour (255, 255, 255)"},
      {"image_scribbles_truncated", "image", "a scribble mask PNG cut to half its bytes",
       [](Case& c) {
         copy_in(c, "img.png");
         io::write_png(c / "scribbles.png", test_image(32, 24, 3));
         truncate_to(c / "scribbles.png", fs::file_size(c / "scribbles.png") / 2);
       },
       "img.png -o out.exr --scribbles scribbles.png", "error: scribbles.png: cannot decode image"},
      {"image_mask_size", "image", "a 8x6 mask for a 32x24 image",
       [](Case& c) {
         copy_in(c, "img.png");
         io::write_png(c / "mask.png", ImageF(8, 6, 1, 1.0f));
       },
       "img.png -o out.exr --mask mask.png", "error: mask.png: mask size differs from img.png"},
      {"image_levels_0", "image", "--levels 0", img, "img.png -o out.exr --levels 0",
       "error: IntrinsicOptions.levels = 0: must be in [1, 16]"},
      {"image_threads_negative", "image", "--threads -1", img, "img.png -o out.exr --threads -1",
       "error: --threads: must be >= 0, got -1"},
      {"image_scribbles_size_differs", "image",
       "a 64x48 scribble mask, red outside the 32x24 image",
       [](Case& c) {
         copy_in(c, "img.png");
         ImageF scribbles(64, 48, 3, 0.0f);
         for (int y = 30; y < 40; ++y)
           for (int x = 40; x < 50; ++x) scribbles(x, y, 0) = 1.0f;
         io::write_png(c / "scribbles.png", scribbles);
       },
       "img.png -o out.exr --scribbles scribbles.png",
       "error: scribbles.png: the scribble mask is 64x48, the image img.png is 32x24"},
      {"image_preview_under_file", "image",
       "--preview under a regular file (nothing written: the folder fails before the solve)",
       [](Case& c) {
         copy_in(c, "img.png");
         test::write_text(c / "afile", "a regular file\n");
       },
       "img.png -o out.exr --preview afile/strip.png", "error: afile: cannot create folder: Not a directory"},
      {"image_preview_write_fails", "image",
       "out.albedo.png is a folder: the strip and out.input.png, written before it, are removed again",
       [](Case& c) {
         copy_in(c, "img.png");
         fs::create_directories(c / "out.albedo.png");
       },
       "img.png -o out.exr --preview strip.png", "error: out.albedo.png: cannot replace file: Is a directory"},
      {"image_encoding_unknown", "image", "--input-encoding bt709", img, "img.png -o out.exr --input-encoding bt709",
       "error: --input-encoding: bt709 not in {"},
      {"image_input_missing", "image", "an input that does not exist", {}, "missing.png -o out.exr",
       "error: missing.png: no such file or folder"},
      {"image_output_under_file", "image", "-o under a regular file",
       [=](Case& c) {
         copy_in(c, "img.png");
         afile(c);
       },
       "img.png -o afile/out.exr", "error: afile: cannot create folder: Not a directory"},
      {"image_full_disk_last_block", "image",
       "a file size limit (ulimit -f) that cuts the EXR within its last 4 KB, the part written when the file is closed",
       [](Case& c) {
         copy_in(c, "img.png");
         file_size_limit(c, shared().exr_bytes - 1);
       },
       "ulimit -f {blocks}; img.png -o out.exr --method constant --no-previews",
       "error: out.exr: cannot write file: File too large"},

      // ---- intrinsic-rgbd -----------------------------------------------------------------
      {"rgbd_control", "rgbd", "the rendered 3-frame sequence", seq, rgbd("--reconstruct-only"), "", Outcome::kSuccess,
       {"out/mesh.ply", "out/trajectory.txt", "out/report.json"}},
      {"rgbd_frames_1x1", "rgbd", "color/ + depth/ folders of two 1x1 frames (success)",
       [](Case& c) {
         for (const char* k : {"0", "1"}) {
           io::write_png(c / (std::string("one/color/") + k + ".png"), ImageF(1, 1, 3, 0.5f));
           io::write_png_u16(c / (std::string("one/depth/") + k + ".png"), ImageU16(1, 1, 1, 2000));  // 2 m
         }
         test::write_text(c / "one/camera.json", R"({"fx": 1, "fy": 1, "cx": 0, "cy": 0})");
       },
       "one -o out --no-previews --threads 1", "", Outcome::kSuccess, {"out/frames/0.exr", "out/mesh.ply"}},
      {"rgbd_frames_non_finite", "rgbd",
       "color/ + depth/ folders of two 4x4 EXR frames, frame 1 with a NaN colour and an infinite depth (success)",
       [](Case& c) {
         for (const char* k : {"0", "1"}) {
           ImageF color(4, 4, 3, 0.5f), depth(4, 4, 1, 2.0f);
           if (k[0] == '1') {
             color(1, 2, 0) = std::numeric_limits<float>::quiet_NaN();
             depth(3, 0) = std::numeric_limits<float>::infinity();
           }
           io::write_exr(c / (std::string("exr/color/") + k + ".exr"), color, {}, false);
           io::write_exr(c / (std::string("exr/depth/") + k + ".exr"), depth, {}, false);
         }
         test::write_text(c / "exr/camera.json", R"({"fx": 4, "fy": 4, "cx": 1.5, "cy": 1.5})");
       },
       "exr -o out --no-previews --threads 1",
       "warning: frame 1 (1): 2 pixels with a NaN or infinite value, read as black (colour) or invalid (depth)",
       Outcome::kSuccess, {"out/report.json"},
       [](const Case& c, const std::string&) -> std::string {
         const std::string report = test::read_text(c / "out/report.json");
         return report.find("\"non_finite_frames\"") != std::string::npos &&
                        report.find("\"pixels\": 2") != std::string::npos
                    ? ""
                    : "report.json does not list frame 1's 2 non-finite pixels:\n" + report;
       }},
      {"rgbd_first_depth_smaller", "rgbd", "frame 0's depth PNG 16x12 in a 32x24 sequence",
       [](Case& c) {
         copy_in(c, "seq");
         io::write_png_u16(c / ("seq/depth/" + kF0 + ".png"), ImageU16(16, 12, 1, 5000));
       },
       rgbd("--reconstruct-only"), "error: seq/depth/" + kF0 + ".png: image is 16x12, the camera is 32x24"},
      {"rgbd_colour_smaller_skip", "rgbd", "frame 1's colour PNG 16x12 (skipped: exit 1, the rest written)",
       [](Case& c) {
         copy_in(c, "seq");
         resize_colour(c, "seq/rgb/" + kF1 + ".png", 16, 12);
       },
       rgbd("--no-previews"),
       "warning: frame 1 (" + kF1 + ") skipped: seq/rgb/" + kF1 + ".png: image is 16x12, the camera is 32x24",
       Outcome::kSkipped, {"out/report.json", "out/frames/" + kF0 + ".exr"}},
      {"rgbd_colour_smaller_stop", "rgbd", "frame 1's colour PNG 16x12, --on-bad-frame stop",
       [](Case& c) {
         copy_in(c, "seq");
         resize_colour(c, "seq/rgb/" + kF1 + ".png", 16, 12);
       },
       rgbd("--no-previews --on-bad-frame stop"),
       "error: frame 1 (" + kF1 + "): seq/rgb/" + kF1 + ".png: image is 16x12, the camera is 32x24"},
      {"rgbd_depth_truncated_skip", "rgbd", "frame 1's depth PNG cut to 40 bytes (skipped)",
       [](Case& c) {
         copy_in(c, "seq");
         truncate_to(c / ("seq/depth/" + kF1 + ".png"), 40);
       },
       rgbd("--reconstruct-only"), "warning: frame 1 (" + kF1 + ") skipped: seq/depth/" + kF1 + ".png: cannot read image",
       Outcome::kSkipped, {"out/report.json", "out/mesh.ply"}},
      {"rgbd_depth_truncated_stop", "rgbd", "frame 1's depth PNG cut to 40 bytes, --on-bad-frame stop",
       [](Case& c) {
         copy_in(c, "seq");
         truncate_to(c / ("seq/depth/" + kF1 + ".png"), 40);
       },
       rgbd("--reconstruct-only --on-bad-frame stop"),
       "error: frame 1 (" + kF1 + "): seq/depth/" + kF1 + ".png: cannot read image"},
      {"rgbd_colour_garbage_skip", "rgbd", "frame 2's colour PNG replaced by random bytes (skipped)",
       [](Case& c) {
         copy_in(c, "seq");
         write_garbage(c / ("seq/rgb/" + kF2 + ".png"), 2000);
       },
       rgbd("--no-previews"), "warning: frame 2 (" + kF2 + ") skipped: seq/rgb/" + kF2 + ".png: cannot read image",
       Outcome::kSkipped, {"out/report.json", "out/frames/" + kF1 + ".exr"}},
      {"rgbd_colour_garbage_stop", "rgbd", "frame 2's colour PNG replaced by random bytes, --on-bad-frame stop",
       [](Case& c) {
         copy_in(c, "seq");
         write_garbage(c / ("seq/rgb/" + kF2 + ".png"), 2000);
       },
       rgbd("--no-previews --on-bad-frame stop"),
       "error: frame 2 (" + kF2 + "): seq/rgb/" + kF2 + ".png: cannot read image"},
      {"rgbd_depth_zero", "rgbd", "every depth PNG all 0 (no valid depth)",
       [](Case& c) {
         copy_in(c, "seq");
         for (const std::string& f : {kF0, kF1, kF2}) fill_depth(c, f, 0);
       },
       rgbd("--reconstruct-only"), "error: none of the 3 frames has a depth value within"},
      {"rgbd_depth_zero_video", "rgbd", "every depth PNG all 0, the intrinsic video",
       [](Case& c) {
         copy_in(c, "seq");
         for (const std::string& f : {kF0, kF1, kF2}) fill_depth(c, f, 0);
       },
       rgbd("--no-previews"), "error: none of the 3 frames has a depth value within"},
      {"rgbd_depth_saturated", "rgbd", "every depth PNG all 65535 (13.1 m, past --depth-max)",
       [](Case& c) {
         copy_in(c, "seq");
         for (const std::string& f : {kF0, kF1, kF2}) fill_depth(c, f, 65535);
       },
       rgbd("--reconstruct-only"), "error: none of the 3 frames has a depth value within"},
      {"rgbd_first_depth_3_channels", "rgbd", "frame 0's depth PNG with 3 channels",
       [](Case& c) {
         copy_in(c, "seq");
         fill_depth(c, kF0, 5000, 3);
       },
       rgbd("--reconstruct-only"), "error: seq/depth/" + kF0 + ".png: a depth image must have one channel, found 3"},
      {"rgbd_depth_3_channels_skip", "rgbd", "frame 1's depth PNG with 3 channels (skipped)",
       [](Case& c) {
         copy_in(c, "seq");
         fill_depth(c, kF1, 5000, 3);
       },
       rgbd("--reconstruct-only"),
       "warning: frame 1 (" + kF1 + ") skipped: seq/depth/" + kF1 + ".png: a depth image must have one channel, found 3",
       Outcome::kSkipped, {"out/report.json"}},
      {"rgbd_depth_3_channels_stop", "rgbd", "frame 1's depth PNG with 3 channels, --on-bad-frame stop",
       [](Case& c) {
         copy_in(c, "seq");
         fill_depth(c, kF1, 5000, 3);
       },
       rgbd("--reconstruct-only --on-bad-frame stop"),
       "error: frame 1 (" + kF1 + "): seq/depth/" + kF1 + ".png: a depth image must have one channel, found 3"},
      {"rgbd_depth_scale_negative", "rgbd", "--depth-scale -1", seq, rgbd("--reconstruct-only --depth-scale -1"),
       "error: --depth-scale: must be > 0, got -1"},
      {"rgbd_camera_depth_scale_negative", "rgbd", "camera.json with \"depth_scale\": -5000",
       [](Case& c) {
         copy_in(c, "seq");
         test::write_text(c / "seq/camera.json",
                          R"({"width": 32, "height": 24, "fx": 26.25, "fy": 26.25, "cx": 15.5, "cy": 11.5, "depth_scale": -5000})");
       },
       rgbd("--reconstruct-only"), "error: seq/camera.json: depth_scale must be a positive number"},
      {"rgbd_rgb_txt_unsorted", "rgbd", "rgb.txt in reverse time order, no associations.txt (success: sorted)",
       [](Case& c) {
         copy_in(c, "seq");
         fs::remove(c / "seq/associations.txt");
         edit_lines(c / "seq/rgb.txt", [](std::vector<std::string>& lines) {
           std::reverse(lines.begin() + static_cast<std::ptrdiff_t>(line_starting(lines, "17")), lines.end());
         });
       },
       rgbd("--reconstruct-only"), "", Outcome::kSuccess, {"out/trajectory.txt"}, trajectory_in_time_order},
      {"rgbd_associations_unsorted", "rgbd", "associations.txt in reverse time order (success: sorted)",
       [](Case& c) {
         copy_in(c, "seq");
         edit_lines(c / "seq/associations.txt", [](std::vector<std::string>& lines) {
           std::reverse(lines.begin() + static_cast<std::ptrdiff_t>(line_starting(lines, "17")), lines.end());
         });
       },
       rgbd("--reconstruct-only"), "", Outcome::kSuccess, {"out/trajectory.txt"}, trajectory_in_time_order},
      {"rgbd_rgb_txt_duplicate", "rgbd", "rgb.txt giving frame 1 frame 0's time stamp, no associations.txt",
       [](Case& c) {
         copy_in(c, "seq");
         fs::remove(c / "seq/associations.txt");
         edit_lines(c / "seq/rgb.txt", [](std::vector<std::string>& lines) {
           lines[line_starting(lines, kF1)] = kF0 + " rgb/" + kF1 + ".png";
         });
       },
       rgbd("--reconstruct-only"), "error: seq/rgb.txt:5: time stamp " + kF0 + " is listed twice (line 4 and 5)"},
      {"rgbd_associations_duplicate", "rgbd", "associations.txt listing frame 1 twice",
       [](Case& c) {
         copy_in(c, "seq");
         edit_lines(c / "seq/associations.txt",
                    [](std::vector<std::string>& lines) { lines.push_back(lines[line_starting(lines, kF1)]); });
       },
       rgbd("--reconstruct-only"), "error: seq/associations.txt:4: time stamp " + kF1 + " is listed twice (line 2 and 4)"},
      {"rgbd_listed_depth_missing", "rgbd", "frame 1's depth PNG deleted",
       [](Case& c) {
         copy_in(c, "seq");
         fs::remove(c / ("seq/depth/" + kF1 + ".png"));
       },
       rgbd("--reconstruct-only"),
       "error: seq/associations.txt:2: listed file seq/depth/" + kF1 + ".png does not exist"},
      {"rgbd_listed_colour_missing", "rgbd", "frame 1's colour PNG deleted, no associations.txt",
       [](Case& c) {
         copy_in(c, "seq");
         fs::remove(c / "seq/associations.txt");
         fs::remove(c / ("seq/rgb/" + kF1 + ".png"));
       },
       rgbd("--reconstruct-only"), "error: seq/rgb.txt:5: listed file seq/rgb/" + kF1 + ".png does not exist"},
      {"rgbd_groundtruth_malformed", "rgbd", "groundtruth.txt line 3 with 4 fields",
       [](Case& c) {
         copy_in(c, "seq");
         edit_lines(c / "seq/groundtruth.txt", [](std::vector<std::string>& lines) { lines[2] = kF0 + " 1 2 3"; });
       },
       rgbd("--reconstruct-only"), "error: seq/groundtruth.txt:3: expected 8 fields"},
      {"rgbd_frames_out_of_range", "rgbd", "--frames 5:9 of 3 frames", seq, rgbd("--reconstruct-only --frames 5:9"),
       "error: --frames 5:9 selects no frame of the 3 in the sequence"},
      {"rgbd_intrinsics_malformed", "rgbd", "--intrinsics 1,2,x,4", seq, rgbd("--reconstruct-only --intrinsics 1,2,x,4"),
       "error: --intrinsics: 'x' is not a number"},
      {"rgbd_on_bad_frame_unknown", "rgbd", "--on-bad-frame ignore", seq, rgbd("--on-bad-frame ignore"),
       "error: --on-bad-frame: ignore not in {"},
      {"rgbd_strokes_bad_json", "rgbd", "a stroke file cut after line 1",
       [](Case& c) {
         copy_in(c, "seq");
         test::write_text(c / "strokes.json", "{\"strokes\": [\n");
       },
       rgbd("--strokes strokes.json"), "error: strokes.json:2: invalid JSON"},
      {"rgbd_stroke_frame_out_of_range", "rgbd", "a stroke on frame 7 of 3",
       [](Case& c) {
         copy_in(c, "seq");
         test::write_text(c / "strokes.json",
                          R"({"strokes": [{"type": "constant_shading", "frame": 7, "points": [[3, 4]]}]})");
       },
       rgbd("--strokes strokes.json"), "error: strokes.json: strokes[0].frame 7 is not among the frames processed (0 to 2)"},
      {"rgbd_output_under_file", "rgbd", "-o under a regular file",
       [=](Case& c) {
         copy_in(c, "seq");
         afile(c);
       },
       "seq -o afile/out --reconstruct-only", "error: afile/out: cannot create the output folder: Not a directory"},
      {"rgbd_full_disk", "rgbd", "a file size limit of 64 KB (ulimit -f): the frames fit, the mesh does not",
       [](Case& c) {
         copy_in(c, "seq");
         file_size_limit(c, 64 << 10);
       },
       "ulimit -f {blocks}; " + rgbd("--no-previews"), "error: out/mesh.ply: cannot write PLY"},

      // ---- intrinsic-collection -----------------------------------------------------------
      {"collection_control", "collection", "the rendered 3-photo collection, text model", col, kCol, "",
       Outcome::kSuccess, {"out/view_00.exr", "out/view_02.albedo.png", "out/report.json"}},
      {"collection_control_binary", "collection", "the same model as .bin files", col_bin, kColBin, "",
       Outcome::kSuccess, {"out/view_01.exr", "out/report.json"}},
      {"collection_cameras_txt_truncated", "collection", "cameras.txt cut in the middle of its camera line",
       [](Case& c) {
         copy_in(c, "col");
         truncate_to(c / "col/sparse/cameras.txt", test::read_text(c / "col/sparse/cameras.txt").find(" 48 36 57") + 9);
       },
       kCol, "error: col/sparse/cameras.txt:4: PINHOLE has 4 parameters, found 1"},
      {"collection_images_txt_truncated", "collection", "images.txt cut after image 3's first line",
       [](Case& c) {
         copy_in(c, "col");
         const std::string text = test::read_text(c / "col/sparse/images.txt");
         truncate_to(c / "col/sparse/images.txt", text.find("view_02.png") + 12);
       },
       kCol, "error: col/sparse/images.txt:9: image 3 has no POINTS2D line"},
      {"collection_points_txt_truncated", "collection", "points3D.txt cut in the middle of its last line",
       [](Case& c) {
         copy_in(c, "col");
         const std::string text = test::read_text(c / "col/sparse/points3D.txt");
         const std::size_t last = text.rfind('\n', text.size() - 2) + 1;
         truncate_to(c / "col/sparse/points3D.txt", last + (text.size() - last) / 3);
         c.vars["line"] = std::to_string(1 + std::count(text.begin(), text.begin() + static_cast<std::ptrdiff_t>(last), '\n'));
       },
       kCol, "error: col/sparse/points3D.txt:{line}: expected at least 8 fields"},
      {"collection_cameras_bin_truncated", "collection", "cameras.bin cut in its camera record",
       [](Case& c) {
         copy_in(c, "col-bin");
         truncate_to(c / "col-bin/sparse/cameras.bin", 8 + 20);
       },
       kColBin, "error: col-bin/sparse/cameras.bin: record 0: truncated"},
      {"collection_images_bin_truncated", "collection", "images.bin without its last 5 bytes",
       [](Case& c) {
         copy_in(c, "col-bin");
         truncate_to(c / "col-bin/sparse/images.bin", fs::file_size(c / "col-bin/sparse/images.bin") - 5);
       },
       kColBin, "error: col-bin/sparse/images.bin: record 2: truncated"},
      {"collection_points_bin_truncated", "collection", "points3D.bin without its last 5 bytes",
       [](Case& c) {
         copy_in(c, "col-bin");
         truncate_to(c / "col-bin/sparse/points3D.bin", fs::file_size(c / "col-bin/sparse/points3D.bin") - 5);
         c.vars["last"] = std::to_string(shared().points - 1);
       },
       kColBin, "error: col-bin/sparse/points3D.bin: record {last}: truncated"},
      {"collection_camera_model_unknown_txt", "collection", "cameras.txt naming camera model FISHEYE",
       [](Case& c) {
         copy_in(c, "col");
         edit_lines(c / "col/sparse/cameras.txt",
                    [](std::vector<std::string>& lines) { lines[3] = "1 FISHEYE 48 36 57 57 24 18"; });
       },
       kCol, "error: col/sparse/cameras.txt:4: unsupported camera model 'FISHEYE'"},
      {"collection_camera_model_unknown_bin", "collection", "cameras.bin with camera model id 99",
       [](Case& c) {
         copy_in(c, "col-bin");
         std::string bytes = test::read_text(c / "col-bin/sparse/cameras.bin");
         bytes[8 + 4] = 99;  // the model id after the count and the camera id
         test::write_text(c / "col-bin/sparse/cameras.bin", bytes);
       },
       kColBin, "error: col-bin/sparse/cameras.bin: record 0: camera 1: unsupported camera model id 99"},
      {"collection_point_unknown_image_txt", "collection", "points3D.txt: point 1's track names image 9",
       [](Case& c) {
         copy_in(c, "col");
         edit_lines(c / "col/sparse/points3D.txt", [](std::vector<std::string>& lines) {
           std::string& line = lines[line_starting(lines, "1 ")];
           line = line.substr(0, line.rfind(" 1 0")) + " 9 0" + line.substr(line.rfind(" 1 0") + 4);
         });
       },
       kCol, "error: col/sparse/points3D.txt:4: 3D point 1: track element 0 (image 9, 2D point 0) names an unknown image"},
      {"collection_point_unknown_image_bin", "collection", "points3D.bin: point 1's track names image 9",
       [](Case& c) {
         copy_in(c, "col-bin");
         std::string bytes = test::read_text(c / "col-bin/sparse/points3D.bin");
         // Record 0: id, xyz, rgb, error, track length, then the first element's image id.
         bytes[8 + 8 + 24 + 3 + 8 + 8] = 9;
         test::write_text(c / "col-bin/sparse/points3D.bin", bytes);
       },
       kColBin, "error: col-bin/sparse/points3D.bin: record 0: 3D point 1: track element 0 (image 9, 2D point 0) names an unknown image"},
      {"collection_image_missing", "collection", "view_01.png deleted from the image folder",
       [](Case& c) {
         copy_in(c, "col");
         fs::remove(c / "col/images/view_01.png");
       },
       kCol, "error: 1 of 3 registered images are missing from col/images: view_01.png"},
      {"collection_photo_truncated", "collection", "view_01.png cut to half its bytes",
       [](Case& c) {
         copy_in(c, "col");
         truncate_to(c / "col/images/view_01.png", fs::file_size(c / "col/images/view_01.png") / 2);
       },
       kCol, "error: col/images/view_01.png: cannot decode image"},
      {"collection_photo_wrong_size", "collection", "view_01.png 24x18 for a 48x36 camera",
       [](Case& c) {
         copy_in(c, "col");
         io::write_png(c / "col/images/view_01.png", test_image(24, 18, 3));
       },
       kCol, "error: col/images/view_01.png is 24x18 but its camera 1 is 48x36"},
      {"collection_no_model", "collection", "a model folder without model files",
       [](Case& c) {
         copy_in(c, "col");
         fs::create_directories(c / "col/empty");
       },
       "--model col/empty --images col/images -o out", "error: col/empty: no COLMAP model"},
      {"collection_max_size_small", "collection", "--max-size 2", col, kCol + " --max-size 2",
       "error: --max-size: Value 2 not in range 8 to 100000"},
      {"collection_decompose_unknown", "collection", "--decompose nope.png", col, kCol + " --decompose nope.png",
       "error: decompose: nope.png is not a registered image of the model"},
      {"collection_output_under_file", "collection", "-o under a regular file",
       [=](Case& c) {
         copy_in(c, "col");
         afile(c);
       },
       "--model col/sparse --images col/images -o afile/out", "error: afile/out: cannot create the output folder: Not a directory"},
      {"collection_full_disk", "collection", "a file size limit of 16 KB (ulimit -f): the first layers EXR does not fit",
       [](Case& c) {
         copy_in(c, "col");
         file_size_limit(c, 16 << 10);
       },
       "ulimit -f {blocks}; " + kCol, "error: out/view_00.exr: cannot write file: File too large"},
      {"collection_transfer_output_under_file", "collection", "transfer -o under a regular file",
       [=](Case& c) {
         copy_in(c, "col");
         afile(c);
       },
       "transfer --model col/sparse --images col/images --from view_00.png --to view_01.png -o afile/relit.exr",
       "error: afile: cannot create folder: Not a directory"},

      // ---- intrinsic-eval -----------------------------------------------------------------
      {"eval_control", "eval", "a layers EXR and its exact ground truth", eval, kEval, "", Outcome::kSuccess, {},
       [](const Case&, const std::string& out) {
         return out.find("\"mit_lmse\"") != std::string::npos ? "" : "no mit_lmse printed";
       }},
      {"eval_1x1", "eval", "1x1 prediction and ground truth (LMSE needs a 20 px window)",
       [](Case& c) {
         io::IntrinsicLayers layers;
         layers.input = layers.albedo = layers.shading = ImageF(1, 1, 3, 0.5f);
         io::write_layers(c / "pred.exr", layers);
         io::write_exr(c / "albedo.exr", layers.albedo);
         io::write_exr(c / "shading.exr", layers.shading);
       },
       "image --pred pred.exr --albedo albedo.exr --shading shading.exr",
       "error: --pred pred.exr: lmse_grey: the image (1x1) is smaller than one 20 px window"},
      {"eval_pred_garbage", "eval", "--pred of random bytes",
       [](Case& c) {
         copy_in(c, "eval");
         write_garbage(c / "eval/pred.exr", 2000);
       },
       kEval, "error: eval/pred.exr: cannot read image"},
      {"eval_pred_truncated", "eval", "--pred without its last 50 bytes",
       [](Case& c) {
         copy_in(c, "eval");
         truncate_to(c / "eval/pred.exr", fs::file_size(c / "eval/pred.exr") - 50);
       },
       kEval, "error: eval/pred.exr: cannot decode image"},
      {"eval_pred_plain_rgb", "eval", "--pred a plain RGB EXR (no albedo.* channels)",
       [](Case& c) {
         copy_in(c, "eval");
         io::write_exr(c / "eval/pred.exr", test_image(32, 24, 3));
       },
       kEval, "error: eval/pred.exr: missing channel 'albedo.R'"},
      {"eval_albedo_size", "eval", "--albedo 16x12 for a 32x24 prediction",
       [](Case& c) {
         copy_in(c, "eval");
         io::write_exr(c / "eval/albedo.exr", test_image(16, 12, 3));
       },
       kEval, "error: size mismatch: --albedo eval/albedo.exr is 16x12 but --pred eval/pred.exr is 32x24"},
      {"eval_albedo_5_channels", "eval", "--albedo with 5 channels",
       [](Case& c) {
         copy_in(c, "eval");
         io::write_exr(c / "eval/albedo.exr", test_image(32, 24, 5));
       },
       kEval, "error: --albedo eval/albedo.exr has 5 channels; expected 1 (grey) or 3 (RGB)"},
      {"eval_shading_0x0", "eval", "--shading a PNG whose header says 0x0",
       [](Case& c) {
         copy_in(c, "eval");
         write_zero_size_png(c / "eval/shading.png");
       },
       "image --pred eval/pred.exr --albedo eval/albedo.exr --shading eval/shading.png",
       "error: eval/shading.png: cannot read image"},
      {"eval_mask_float", "eval", "--mask a float EXR",
       [](Case& c) {
         copy_in(c, "eval");
         io::write_exr(c / "eval/mask.exr", ImageF(32, 24, 1, 1.0f));
       },
       kEval + " --mask eval/mask.exr", "error: eval/mask.exr: expected an 8- or 16-bit integer image"},
      {"eval_stdout_full", "eval", "stdout on a full disk (/dev/full)", eval, kEval + " > /dev/full",
       "error: stdout: cannot write"},
      {"eval_judgements_bad_json", "eval", "a judgement file cut after line 2",
       [](Case& c) {
         copy_in(c, "eval");
         test::write_text(c / "judgements.json", "{\"intrinsic_points\": [\n  {\"id\": 1,\n");
       },
       "whdr --pred eval/pred.exr --judgements judgements.json", "error: judgements.json:3: invalid JSON"},
      {"eval_delta_negative", "eval", "whdr --delta -1",
       [](Case& c) {
         copy_in(c, "eval");
         test::write_text(c / "judgements.json", "{}");
       },
       "whdr --pred eval/pred.exr --judgements judgements.json --delta -1", "error: --delta: must be >= 0, got -1"},
      {"eval_temporal_missing_prediction", "eval", "temporal: frame 1's layers EXR deleted",
       [](Case& c) {
         copy_in(c, "seq");
         copy_in(c, "pred");
         fs::remove(c / ("pred/" + kF1 + ".exr"));
       },
       kTemporal, "error: missing prediction pred/" + kF1 + ".exr (frame 1)"},
      {"eval_temporal_trajectory_malformed", "eval", "temporal: --trajectory line 2 with 3 fields",
       [](Case& c) {
         copy_in(c, "seq");
         copy_in(c, "pred");
         test::write_text(c / "trajectory.txt", "# poses\n" + kF0 + " 1 2\n");
       },
       kTemporal + " --trajectory trajectory.txt", "error: trajectory.txt:2: expected 8 fields"},
      {"eval_temporal_frames_empty", "eval", "temporal --frames 9:", temporal, kTemporal + " --frames 9:",
       "error: --frames 9: selects none of the 3 frames"},
      {"eval_temporal_stride_zero", "eval", "temporal --stride 0", temporal, kTemporal + " --stride 0",
       "error: --stride: Value 0 not in range 1 to 65536"},

      // ---- intrinsic-synth ----------------------------------------------------------------
      {"synth_size_8x8", "synth", "rgbd --size 8x8, the smallest (success)", {}, "rgbd -o out --frames 2 --size 8x8", "",
       Outcome::kSuccess, {"out/rgb.txt", "out/camera.json"}},
      {"synth_size_0x0", "synth", "--size 0x0", {}, "rgbd -o out --size 0x0",
       "error: --size '0x0': each side must lie in [8, 8192]"},
      {"synth_size_malformed", "synth", "--size 64", {}, "rgbd -o out --size 64", "error: --size '64' is not WIDTHxHEIGHT"},
      {"synth_frames_zero", "synth", "rgbd --frames 0", {}, "rgbd -o out --frames 0",
       "error: --frames: Value 0 not in range 1 to 100000"},
      {"synth_views_one", "synth", "collection --views 1", {}, "collection -o out --views 1",
       "error: --views: Value 1 not in range 2 to 10000"},
      {"synth_output_not_empty", "synth", "-o a folder that holds a file",
       [](Case& c) { test::write_text(c / "full/keep.txt", "keep\n"); }, "rgbd -o full --frames 2 --size 8x8",
       "error: full: folder is not empty (pass --force to replace it)"},
      {"synth_output_under_file", "synth", "-o under a regular file", afile, "rgbd -o afile/out --frames 2 --size 8x8",
       "error: afile/out: cannot create the output folder: Not a directory"},
      {"synth_full_disk", "synth", "a file size limit of 4 KB (ulimit -f): the first colour PNG of 64x48 does not fit",
       [](Case& c) { file_size_limit(c, 4 << 10); }, "ulimit -f {blocks}; rgbd -o out --frames 3 --size 64x48",
       "error: out/rgb/" + kF0 + ".png: cannot write file: File too large"},
  };
  return rows;
}

// ---------------------------------------------------------------------------------------------
// Running

struct Result {
  int status = 0;
  std::string out, err;
  std::string command;
  std::vector<std::string> before, after;  // the case folder's files (path and size)
  std::string setup_error;
};

std::vector<std::string> listing(const fs::path& dir) {
  std::vector<std::string> files;
  for (const auto& entry : fs::recursive_directory_iterator(dir)) {
    std::string line = fs::relative(entry.path(), dir).string();
    if (entry.is_regular_file()) line += " (" + std::to_string(entry.file_size()) + " bytes)";
    else if (entry.is_directory()) line += "/";
    files.push_back(line);
  }
  std::sort(files.begin(), files.end());
  return files;
}

std::string fill(std::string text, const std::map<std::string, std::string>& vars) {
  for (const auto& [name, value] : vars)
    for (std::size_t at; (at = text.find("{" + name + "}")) != std::string::npos;)
      text.replace(at, name.size() + 2, value);
  return text;
}

// Splits leading shell statements ("ulimit -f 8; ") from the tool's arguments.
std::pair<std::string, std::string> split_prefix(const std::string& args) {
  const std::size_t semicolon = args.rfind("; ");
  if (args.rfind("ulimit", 0) != 0 || semicolon == std::string::npos) return {"", args};
  return {args.substr(0, semicolon + 2), args.substr(semicolon + 2)};
}

// The rows whose cases this run checks: all, unless --gtest_filter picks some.
std::vector<Row> selected(std::vector<Row> rows) {
  const ::testing::TestSuite* suite = ::testing::UnitTest::GetInstance()->current_test_suite();
  std::set<std::string> chosen;
  for (int i = 0; suite && i < suite->total_test_count(); ++i) {
    const std::string name = suite->GetTestInfo(i)->name();  // AnswersAsTheTableSays/<row>
    if (suite->GetTestInfo(i)->should_run()) chosen.insert(name.substr(name.find('/') + 1));
  }
  rows.erase(std::remove_if(rows.begin(), rows.end(), [&](const Row& row) { return !chosen.contains(row.name); }),
             rows.end());
  return rows;
}

class Matrix {
 public:
  // Each table runs once, when its first case is checked.
  static const Matrix& main() {
    static const Matrix matrix(selected(matrix_rows()));
    return matrix;
  }
  const Row& row(const std::string& name) const { return *rows_.at(name); }
  const Result& result(const std::string& name) const { return results_.at(name); }
  const std::map<std::string, std::string>& vars(const std::string& name) const { return vars_.at(name); }
  fs::path case_dir(const std::string& name) const { return root_.path() / "cases" / name; }

 private:
  explicit Matrix(std::vector<Row> rows) : all_(std::move(rows)) {
    shared();
    for (const Row& row : all_) {
      if (!rows_.emplace(row.name, &row).second) throw std::runtime_error("two rows named " + row.name);
      Case c{case_dir(row.name), {}};
      fs::create_directories(c.dir);
      Result& result = results_[row.name];
      try {
        if (row.make) row.make(c);
      } catch (const std::exception& e) {
        result.setup_error = e.what();
      }
      result.before = listing(c.dir);
      const auto [prefix, args] = split_prefix(fill(row.args, c.vars));
      const fs::path log = root_.path() / "logs" / row.name;
      fs::create_directories(log.parent_path());
      result.command = "cd " + shell_quote(c.dir.string()) + " && { " + prefix + shell_quote(tool_path(row.tool)) + " " +
                       args + "; } > " + shell_quote(log.string() + ".out") + " 2> " +
                       shell_quote(log.string() + ".err");
      vars_[row.name] = c.vars;
    }
    // A few at a time: most of a run is the tool's start-up.
    std::atomic<std::size_t> next{0};
    std::vector<std::thread> workers;
    for (int k = 0; k < 3; ++k)
      workers.emplace_back([&] {
        for (std::size_t i; (i = next++) < all_.size();) {
          Result& result = results_.at(all_[i].name);
          if (result.setup_error.empty()) result.status = std::system(result.command.c_str());
        }
      });
    for (std::thread& worker : workers) worker.join();
    for (const Row& row : all_) {
      Result& result = results_.at(row.name);
      const fs::path log = root_.path() / "logs" / row.name;
      result.out = test::read_text(log.string() + ".out");
      result.err = test::read_text(log.string() + ".err");
      result.after = listing(case_dir(row.name));
    }
  }

  test::TempDir root_;
  std::vector<Row> all_;
  std::map<std::string, const Row*> rows_;
  std::map<std::string, Result> results_;
  std::map<std::string, std::map<std::string, std::string>> vars_;
};

std::string join(const std::vector<std::string>& lines) {
  std::string text;
  for (const std::string& line : lines) text += "  " + line + "\n";
  return text;
}

void check_case(const Matrix& matrix, const std::string& name) {
  const Row& row = matrix.row(name);
  const Result& result = matrix.result(row.name);
  ASSERT_EQ(result.setup_error, "") << "making the input failed";
  const std::string message = fill(row.message, matrix.vars(row.name));
  const std::string context = "input: " + row.input + "\ncommand: " + result.command + "\nstderr:\n" + result.err;
  switch (row.outcome) {
    case Outcome::kError:
      EXPECT_TRUE(WIFEXITED(result.status) && WEXITSTATUS(result.status) != 0)
          << "expected a non-zero exit, got status " << result.status << "\n" << context;
      EXPECT_NE(result.err.find("error: "), std::string::npos) << context;
      EXPECT_NE(result.err.find(message), std::string::npos) << "expected: " << message << "\n" << context;
      EXPECT_EQ(result.after, result.before) << "the run left files behind (before, then after):\n"
                                             << join(result.before) << "--\n" << join(result.after) << context;
      break;
    case Outcome::kSuccess:
    case Outcome::kSkipped: {
      const int code = row.outcome == Outcome::kSuccess ? 0 : 1;
      EXPECT_TRUE(WIFEXITED(result.status) && WEXITSTATUS(result.status) == code)
          << "expected exit " << code << ", got status " << result.status << "\n" << context;
      if (!message.empty()) {
        EXPECT_NE(result.err.find(message), std::string::npos) << "expected: " << message << "\n" << context;
      }
      for (const std::string& output : row.outputs)
        EXPECT_TRUE(fs::exists(matrix.case_dir(row.name) / output)) << output << " missing\n" << join(result.after) << context;
      for (const std::string& file : result.after)
        EXPECT_EQ(file.find(".tmp"), std::string::npos) << "a temporary is left: " << file;
      if (row.check) {
        Case c{matrix.case_dir(row.name), matrix.vars(row.name)};
        EXPECT_EQ(row.check(c, result.out), "") << context;
      }
      break;
    }
  }
}

std::vector<std::string> names_of(const std::vector<Row>& rows) {
  std::vector<std::string> names;
  for (const Row& row : rows) names.push_back(row.name);
  return names;
}

std::string param_name(const ::testing::TestParamInfo<std::string>& param) { return param.param; }

class BadInput : public ::testing::TestWithParam<std::string> {};
TEST_P(BadInput, AnswersAsTheTableSays) { check_case(Matrix::main(), GetParam()); }
INSTANTIATE_TEST_SUITE_P(Tools, BadInput, ::testing::ValuesIn(names_of(matrix_rows())), param_name);


// docs/bad-input.md is the table in words: it must name every case.
TEST(BadInputTable, EveryCaseIsDocumented) {
  const std::string doc = test::read_text(fs::path(INTRINSIC_SOURCE_DIR) / "docs" / "bad-input.md");
  ASSERT_FALSE(doc.empty()) << "cannot read docs/bad-input.md";
  for (const Row& row : matrix_rows())
    EXPECT_NE(doc.find("`" + row.name + "`"), std::string::npos) << row.name << " is not in docs/bad-input.md";
}

}  // namespace
}  // namespace intrinsic
