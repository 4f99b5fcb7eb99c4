// Coherent intrinsic images of a photo collection reconstructed by COLMAP:
//   photo_collection COLMAP_MODEL_FOLDER IMAGES_FOLDER OUT_FOLDER
#include <cstdio>
#include <filesystem>

#include "intrinsic/intrinsic.hpp"

int main(int argc, char** argv) {
  if (argc != 4) {
    std::fprintf(stderr, "usage: photo_collection MODEL IMAGES OUT\n");
    return 2;
  }
  using namespace intrinsic;
  try {
    const collection::PhotoCollection photos = collection::load_photo_collection(argv[1], argv[2]);
    const collection::CoherentResult result = collection::decompose_collection(photos);
    std::filesystem::create_directories(argv[3]);
    for (std::size_t k = 0; k < photos.decomposed.size(); ++k) {
      const collection::CollectionPhoto& photo = photos.photos[static_cast<std::size_t>(photos.decomposed[k])];
      io::IntrinsicLayers layers;
      layers.input = photo.radiance;
      layers.albedo = result.albedo[k];
      layers.shading = result.illumination[k];  // RGB illumination
      io::write_layers(std::filesystem::path(argv[3]) / (std::filesystem::path(photo.name).stem().string() + ".exr"),
                       layers);
    }
    std::printf("%s\n", result.summary.brief().c_str());
  } catch (const Error& error) {
    std::fprintf(stderr, "error: %s\n", error.what());
    return 1;
  }
  return 0;
}
