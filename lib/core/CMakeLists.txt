intrinsic_add_module(NAME core
  SOURCES camera.cpp color.cpp error.cpp large_buffer.cpp parallel.cpp pose.cpp pyramid.cpp statistics.cpp termination.cpp
  PUBLIC_LIBS Eigen3::Eigen
  PRIVATE_LIBS TBB::tbb)
# Headers for the library's own kernels (vector lanes, huge-page buffers): seen by the modules
# and tests in this build, not installed.
target_include_directories(intrinsic_core PUBLIC $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/private>)
