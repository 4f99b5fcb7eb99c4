intrinsic_add_module(NAME io
  SOURCES atomic_file.cpp image_io.cpp
  DEPENDS core
  PRIVATE_LIBS OpenImageIO::OpenImageIO)
