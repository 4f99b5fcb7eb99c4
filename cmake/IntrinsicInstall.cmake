# Installs the headers, the module libraries and a package config, so that another project can
# write `find_package(Intrinsic CONFIG REQUIRED)` and link `Intrinsic::intrinsic`.
include(CMakePackageConfigHelpers)

install(DIRECTORY ${PROJECT_SOURCE_DIR}/include/intrinsic ${PROJECT_BINARY_DIR}/include/intrinsic
        DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})

set(module_targets "")
foreach(module IN LISTS INTRINSIC_MODULES)
  list(APPEND module_targets intrinsic_${module})
endforeach()
install(TARGETS ${module_targets} intrinsic EXPORT IntrinsicTargets
        ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR}
        LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR}
        RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
install(EXPORT IntrinsicTargets NAMESPACE Intrinsic::
        DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/Intrinsic)

configure_package_config_file(${PROJECT_SOURCE_DIR}/cmake/IntrinsicConfig.cmake.in
  ${PROJECT_BINARY_DIR}/IntrinsicConfig.cmake
  INSTALL_DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/Intrinsic)
write_basic_package_version_file(${PROJECT_BINARY_DIR}/IntrinsicConfigVersion.cmake
  COMPATIBILITY SameMinorVersion)
install(FILES ${PROJECT_BINARY_DIR}/IntrinsicConfig.cmake ${PROJECT_BINARY_DIR}/IntrinsicConfigVersion.cmake
              ${PROJECT_SOURCE_DIR}/cmake/IntrinsicSparseDeps.cmake
              ${PROJECT_SOURCE_DIR}/cmake/IntrinsicOpenImageIO.cmake
        DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/Intrinsic)
