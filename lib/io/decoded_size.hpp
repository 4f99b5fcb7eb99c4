#pragma once

#include <cstddef>
#include <filesystem>

#include <OpenImageIO/imageio.h>

namespace intrinsic::io {

// What the image readers share: checks of what a file's header declares against the file's
// size, before anything is allocated by it, and the pixel read itself.

// Throws IoError when `spec` declares far more pixels (of `value_size` bytes per channel) than
// the file at `path` can hold: a few bytes of a corrupt header can declare 100000 x 100000
// pixels, whose buffer alone would exhaust memory. For the image and layer readers.
void check_decoded_size(const std::filesystem::path& path, const OIIO::ImageSpec& spec, std::size_t value_size);

// For an OpenEXR file (by its magic number; other files pass): throws IoError when a header
// attribute declares more bytes than the file holds after it, or the headers end early. OpenEXR
// allocates an attribute's declared size before reading it, so a few corrupt bytes made a read
// allocate up to 2 GB. Call before OpenImageIO opens the file.
void check_exr_header(const std::filesystem::path& path);

// Reads the first subimage's pixels, all channels, converted to `type`, into `data` (width x
// height x channels values). Scanline files are read row by row: OpenImageIO 2.4's read_image
// converts through a buffer of 64 MB, allocated for every image however small. Returns false on
// a read error (the input's geterror() says why).
bool read_all_pixels(OIIO::ImageInput& input, OIIO::TypeDesc type, void* data);

}  // namespace intrinsic::io
