// RgbdSequence::open on a sequence folder whose index, pose and intrinsics files come from the
// input, an archive (fuzz_support.hpp) of the files named below; a file it lacks is absent.
// The folder always holds valid 4x3 images that the index files can name: rgb/1.png,
// rgb/2.png, depth/1.png, depth/2.png (TUM) and frame-00000N.color.png / .depth.png for N = 0, 1
// (7-Scenes, the layout found when the archive has no TUM index files).

#include <string_view>

#include "fuzz_support.hpp"
#include "intrinsic/io/image_io.hpp"
#include "intrinsic/io/rgbd_sequence.hpp"
#include "openimageio_options.hpp"

using namespace intrinsic;

namespace {

const fuzz::fs::path& sequence_folder() {
  static const fuzz::fs::path folder = [] {
    namespace fs = fuzz::fs;
    const fs::path path = fuzz::scratch_dir() / "sequence";
    fs::create_directories(path / "rgb");
    fs::create_directories(path / "depth");
    io::write_png(path / "rgb/1.png", ImageF(4, 3, 3, 0.5f));
    io::write_png_u16(path / "depth/1.png", ImageU16(4, 3, 1, 5000));
    for (const char* name : {"rgb/2.png", "frame-000000.color.png", "frame-000001.color.png"})
      fs::copy_file(path / "rgb/1.png", path / name);
    for (const char* name : {"depth/2.png", "frame-000000.depth.png", "frame-000001.depth.png"})
      fs::copy_file(path / "depth/1.png", path / name);
    return path;
  }();
  return folder;
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  static const bool configured = (fuzz::configure_openimageio(), true);
  (void)configured;
  // Listed names may be absolute paths, which the reader then opens: stay out of /proc and
  // /sys, where reading a file can block (/proc/kmsg) or have effects.
  const std::string_view text(reinterpret_cast<const char*>(data), size);
  if (text.find("/proc") != std::string_view::npos || text.find("/sys") != std::string_view::npos) return 0;
  const fuzz::fs::path& folder = sequence_folder();
  fuzz::lay_out(folder, data, size,
                {"rgb.txt", "depth.txt", "associations.txt", "groundtruth.txt", "camera.json",
                 "camera-intrinsics.txt", "frame-000000.pose.txt", "frame-000001.pose.txt"});
  const auto sequence = fuzz::parse([&] { return io::RgbdSequence::open(folder); });
  if (!sequence) return 0;
  fuzz::check(sequence->size() > 0, "a sequence without frames");
  fuzz::check(sequence->camera().width == 4 && sequence->camera().height == 3,
              "the camera does not have the size of the first frame");
  fuzz::check(sequence->depth_scale() > 0.0, "the depth scale is not positive");
  return 0;
}
