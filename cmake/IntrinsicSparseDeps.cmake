# CHOLMOD (SuiteSparse) and FLANN ship no CMake package on Debian, so imported targets are made
# here. Included by IntrinsicDependencies.cmake and, installed beside it, by the package config.
#   IntrinsicDeps::cholmod  CHOLMOD with the SuiteSparse config library (used through Eigen/CholmodSupport)
#   IntrinsicDeps::flann    FLANN used header-only; its headers include lz4's
if(NOT TARGET IntrinsicDeps::cholmod)
  find_path(INTRINSIC_CHOLMOD_INCLUDE_DIR cholmod.h PATH_SUFFIXES suitesparse REQUIRED)
  find_library(INTRINSIC_CHOLMOD_LIBRARY cholmod REQUIRED)
  find_library(INTRINSIC_SUITESPARSECONFIG_LIBRARY suitesparseconfig REQUIRED)
  add_library(IntrinsicDeps::cholmod INTERFACE IMPORTED)
  set_target_properties(IntrinsicDeps::cholmod PROPERTIES
    INTERFACE_INCLUDE_DIRECTORIES "${INTRINSIC_CHOLMOD_INCLUDE_DIR}"
    INTERFACE_LINK_LIBRARIES "${INTRINSIC_CHOLMOD_LIBRARY};${INTRINSIC_SUITESPARSECONFIG_LIBRARY}")
endif()

if(NOT TARGET IntrinsicDeps::flann)
  find_path(INTRINSIC_FLANN_INCLUDE_DIR flann/flann.hpp REQUIRED)
  find_path(INTRINSIC_LZ4_INCLUDE_DIR lz4.h REQUIRED)
  find_library(INTRINSIC_LZ4_LIBRARY lz4 REQUIRED)
  add_library(IntrinsicDeps::flann INTERFACE IMPORTED)
  set_target_properties(IntrinsicDeps::flann PROPERTIES
    INTERFACE_INCLUDE_DIRECTORIES "${INTRINSIC_FLANN_INCLUDE_DIR};${INTRINSIC_LZ4_INCLUDE_DIR}"
    INTERFACE_LINK_LIBRARIES "${INTRINSIC_LZ4_LIBRARY}")
endif()
