// Decomposes one image into albedo and shading and writes the layers:
//   single_image photo.png layers.exr
#include <cstdio>

#include "intrinsic/intrinsic.hpp"

int main(int argc, char** argv) {
  if (argc != 3) {
    std::fprintf(stderr, "usage: single_image IMAGE OUT.exr\n");
    return 2;
  }
  using namespace intrinsic;
  try {
    solver::IntrinsicProblem problem;
    problem.image = io::read_rgb(argv[1]);  // sRGB files are decoded to linear RGB
    const solver::IntrinsicResult result = solver::decompose(problem);

    io::IntrinsicLayers layers;
    layers.input = problem.image;
    layers.albedo = result.albedo;
    layers.shading = result.shading;
    io::write_layers(argv[2], layers);
    std::printf("%s\n", result.summary.brief().c_str());
  } catch (const Error& error) {
    std::fprintf(stderr, "error: %s\n", error.what());
    return 1;
  }
  return 0;
}
