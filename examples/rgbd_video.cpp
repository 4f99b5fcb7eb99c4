// The intrinsic video of an RGB-D sequence, live style: every frame is tracked, decomposed with
// the fused reflectance and fused back; a constant-shading stroke drawn on the first frame is
// carried to every later frame that sees it.
//   rgbd_video SEQUENCE_FOLDER mesh.ply
#include <cstdio>

#include "intrinsic/intrinsic.hpp"

int main(int argc, char** argv) {
  if (argc != 3) {
    std::fprintf(stderr, "usage: rgbd_video SEQUENCE MESH.ply\n");
    return 2;
  }
  using namespace intrinsic;
  try {
    const io::RgbdSequence sequence = io::RgbdSequence::open(argv[1]);
    video::IntrinsicVideo video(sequence.camera());
    video::VideoSummary summary;
    for (std::size_t i = 0; i < sequence.size(); ++i) {
      const io::RgbdFrame frame = sequence.load(i);
      const video::FrameResult result = video.add_frame(frame.color, frame.depth);
      summary.add(result);
      if (i == 0) {
        // A stroke across the middle of the first view, e.g. from a mouse.
        io::Stroke stroke;
        stroke.type = io::StrokeType::kConstantShading;
        stroke.radius_px = 0.02f * static_cast<float>(sequence.camera().width);
        const float w = static_cast<float>(sequence.camera().width), h = static_cast<float>(sequence.camera().height);
        stroke.points = {{0.4f * w, 0.5f * h}, {0.6f * w, 0.5f * h}};
        std::printf("%s\n", video.add_stroke(stroke, result.world_from_camera).brief().c_str());
      }
      // result.decomposition.albedo / .shading are this frame's layers.
    }
    io::write_ply(argv[2], volume::to_ply(video.mesh()));  // vertex colour: the fused albedo
    std::printf("%s\n", summary.brief().c_str());
  } catch (const Error& error) {
    std::fprintf(stderr, "error: %s\n", error.what());
    return 1;
  }
  return 0;
}
