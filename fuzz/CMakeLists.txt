# Fuzz targets for the file parsers of the io module (docs/fuzzing.md). Each target is
# <name>_fuzzer.cpp, defining LLVMFuzzerTestOneInput; its seeds are corpus/<name>/ and the inputs
# that once broke it regressions/<name>/.
#
# With Clang the targets are libFuzzer binaries, and intrinsic_core and intrinsic_io get
# libFuzzer's coverage instrumentation (scripts/fuzz builds them so, with ASan and UBSan). With
# any other compiler each target links replay_main.cpp instead, which runs the target once on
# every file it is given. Either way every target is a test (label fuzz) that replays its
# corpus and regressions: with INTRINSIC_SANITIZE=ON, under ASan and UBSan.
set(INTRINSIC_FUZZ_TARGETS
  stroke_file scribbles
  colmap_text colmap_binary colmap_fused ply
  rgbd_sequence tum_trajectory camera_json
  layers)

set(libfuzzer OFF)
if(CMAKE_CXX_COMPILER_ID MATCHES "Clang")
  set(libfuzzer ON)
  if(NOT INTRINSIC_SANITIZE)
    # Without a sanitizer runtime nothing defines the coverage callbacks that the instrumented
    # libraries call, and the fuzzers would miss the memory errors they exist to find.
    message(FATAL_ERROR "INTRINSIC_BUILD_FUZZERS with Clang needs INTRINSIC_SANITIZE=ON (see scripts/fuzz)")
  endif()
  foreach(module core io)
    target_compile_options(intrinsic_${module} PRIVATE -fsanitize=fuzzer-no-link)
  endforeach()
endif()

# The targets that read images through OpenImageIO and set its options.
set(image_targets scribbles layers rgbd_sequence)

add_custom_target(fuzzers)
if(NOT libfuzzer)
  add_library(intrinsic_fuzz_replay STATIC replay_main.cpp)  # compiled once for all targets
  intrinsic_set_warnings(intrinsic_fuzz_replay)
endif()
foreach(name IN LISTS INTRINSIC_FUZZ_TARGETS)
  set(target ${name}_fuzzer)
  add_executable(${target} ${name}_fuzzer.cpp)
  target_link_libraries(${target} PRIVATE intrinsic_io)
  intrinsic_set_warnings(${target})
  if(libfuzzer)
    target_compile_options(${target} PRIVATE -fsanitize=fuzzer)
    target_link_options(${target} PRIVATE -fsanitize=fuzzer)
    set(replay -runs=0)  # run the given folders' inputs once, mutate nothing
  else()
    target_link_libraries(${target} PRIVATE intrinsic_fuzz_replay)
    set(replay "")
  endif()
  add_dependencies(fuzzers ${target})
  if(name IN_LIST image_targets)
    target_link_libraries(${target} PRIVATE OpenImageIO::OpenImageIO)
  endif()

  set(inputs ${CMAKE_CURRENT_SOURCE_DIR}/corpus/${name})
  # libFuzzer refuses a folder that does not exist; a target's first regression adds its
  # folder, seen from the next configure on.
  if(IS_DIRECTORY ${CMAKE_CURRENT_SOURCE_DIR}/regressions/${name})
    list(APPEND inputs ${CMAKE_CURRENT_SOURCE_DIR}/regressions/${name})
  endif()
  add_test(NAME fuzz/${name} COMMAND ${target} ${replay} ${inputs})
  set_tests_properties(fuzz/${name} PROPERTIES LABELS fuzz TIMEOUT 300
                       ENVIRONMENT "LSAN_OPTIONS=suppressions=${PROJECT_SOURCE_DIR}/cmake/lsan.supp")
endforeach()
