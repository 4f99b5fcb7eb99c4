# Finds OpenImageIO. Debian 12's package config lists /usr/include/opencv4 among the target's
# include directories although OpenCV is not a dependency of the package; where OpenCV is not
# installed, CMake then refuses to generate. Include directories that do not exist are dropped.
# Included by IntrinsicDependencies.cmake and, installed beside it, by the package config.
find_package(OpenImageIO 2.2 REQUIRED CONFIG)
foreach(property INTERFACE_INCLUDE_DIRECTORIES INTERFACE_SYSTEM_INCLUDE_DIRECTORIES)
  get_target_property(directories OpenImageIO::OpenImageIO ${property})
  if(directories)
    set(existing "")
    foreach(directory IN LISTS directories)
      if(IS_DIRECTORY "${directory}" OR directory MATCHES "^\\$<")
        list(APPEND existing "${directory}")
      endif()
    endforeach()
    set_target_properties(OpenImageIO::OpenImageIO PROPERTIES ${property} "${existing}")
  endif()
endforeach()
