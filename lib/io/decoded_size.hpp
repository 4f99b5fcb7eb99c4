#pragma once

#include <cstddef>
#include <filesystem>

#include <OpenImageIO/imageio.h>

namespace intrinsic::io {

// Throws IoError when `spec` declares far more pixels (of `value_size` bytes per channel) than
// the file at `path` can hold: a few bytes of a corrupt header can declare 100000 x 100000
// pixels, whose buffer alone would exhaust memory. For the image and layer readers.
void check_decoded_size(const std::filesystem::path& path, const OIIO::ImageSpec& spec, std::size_t value_size);

}  // namespace intrinsic::io
