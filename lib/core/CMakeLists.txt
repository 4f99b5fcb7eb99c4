intrinsic_add_module(NAME core
  SOURCES camera.cpp color.cpp error.cpp large_buffer.cpp parallel.cpp pose.cpp pyramid.cpp statistics.cpp
  PUBLIC_LIBS Eigen3::Eigen
  PRIVATE_LIBS TBB::tbb)
