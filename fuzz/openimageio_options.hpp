#pragma once

// OpenImageIO settings of the fuzz targets that read images; call once, before the first read.

#include <OpenImageIO/imageio.h>

namespace intrinsic::fuzz {

inline void configure_openimageio() {
  // Only the reader that the extension names: OpenImageIO would otherwise offer every input it
  // cannot read to each of its other plug-ins (DICOM, FFmpeg, RAW, ...), fuzzing those rather
  // than this project's parser, at a few runs a second.
  OIIO::attribute("try_all_readers", 0);
  // Decoding in the calling thread: waking thread pools for tiny images costs milliseconds a run.
  OIIO::attribute("threads", 1);
  OIIO::attribute("exr_threads", -1);
}

}  // namespace intrinsic::fuzz
