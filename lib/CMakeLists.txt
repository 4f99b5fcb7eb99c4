# Modules in dependency order: each links only the ones above it.
configure_file(${PROJECT_SOURCE_DIR}/cmake/version.hpp.in
               ${PROJECT_BINARY_DIR}/include/intrinsic/core/version.hpp @ONLY)

add_subdirectory(core)
add_subdirectory(io)
add_subdirectory(volume)
add_subdirectory(tracking)
add_subdirectory(strokes)
add_subdirectory(solver)
add_subdirectory(video)
add_subdirectory(synth)
add_subdirectory(eval)
add_subdirectory(collection)

# The umbrella target users link.
add_library(intrinsic INTERFACE)
add_library(Intrinsic::intrinsic ALIAS intrinsic)
foreach(module IN LISTS INTRINSIC_MODULES)
  target_link_libraries(intrinsic INTERFACE intrinsic_${module})
endforeach()

# Written for the layering test: "module: dependencies" in dependency order.
set(layers "")
foreach(module IN LISTS INTRINSIC_MODULES)
  string(APPEND layers "${module}: ${INTRINSIC_DEPENDS_${module}}\n")
endforeach()
file(WRITE ${PROJECT_BINARY_DIR}/layers.txt "${layers}")
