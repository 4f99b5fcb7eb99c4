intrinsic_add_module(NAME io
  SOURCES
    atomic_file.cpp
    image_io.cpp
    layers.cpp
    ply.cpp
    stroke_file.cpp
    rgbd_sequence.cpp
    colmap.cpp
    colmap_camera.cpp
    colmap_text.cpp
    colmap_binary.cpp
    colmap_fused.cpp
    byte_reader.cpp
    text_lines.cpp
  DEPENDS core
  PRIVATE_LIBS OpenImageIO::OpenImageIO nlohmann_json::nlohmann_json)
