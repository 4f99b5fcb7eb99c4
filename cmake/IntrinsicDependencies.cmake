# Third-party packages, all from Debian. Each is found once here so that the modules and the
# installed package config agree on the same list.
find_package(Eigen3 3.3 REQUIRED NO_MODULE)
include(IntrinsicOpenImageIO)
find_package(nlohmann_json 3.9 REQUIRED)
find_package(TBB REQUIRED CONFIG)
find_package(Threads REQUIRED)
include(IntrinsicSparseDeps)

if(INTRINSIC_BUILD_TOOLS)
  find_package(CLI11 2.0 REQUIRED CONFIG)
endif()
