find_package(GTest REQUIRED)

# intrinsic_add_test(<module> <file stem> [LIBS ...]), called from tests/<module>/:
# <stem>.cpp -> one test executable, registered with ctest as one test (one process per file
# rather than per TEST keeps start-up costs, such as OpenImageIO's plug-in loading, once a file).
function(intrinsic_add_test module stem)
  cmake_parse_arguments(T "" "" "LIBS" ${ARGN})
  set(target test_${module}_${stem})
  add_executable(${target} ${stem}.cpp)
  target_link_libraries(${target} PRIVATE intrinsic_${module} intrinsic_test_support ${T_LIBS}
                                          GTest::gtest_main)
  intrinsic_set_warnings(${target})
  add_test(NAME ${module}/${stem} COMMAND ${target})
  set_tests_properties(${module}/${stem} PROPERTIES LABELS ${module})
endfunction()

add_library(intrinsic_test_support STATIC support/test_support.cpp support/analytic_scene.cpp)
target_include_directories(intrinsic_test_support PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(intrinsic_test_support PUBLIC intrinsic_core GTest::gtest)
# The external data sets a few tests also run on (README.md, "Test and benchmark data"): the
# environment variable INTRINSIC_TEST_DATA at test time, else this folder; without either those
# tests skip and say what to provide. INTRINSIC_SHARED_DATA_DIR is the former name, still read.
set(INTRINSIC_TEST_DATA "" CACHE PATH
    "External test data folder (synth-room/, synth-facade/, ...); empty: only INTRINSIC_TEST_DATA in the environment")
set(intrinsic_test_data_dir "${INTRINSIC_TEST_DATA}")
if(intrinsic_test_data_dir STREQUAL "" AND DEFINED INTRINSIC_SHARED_DATA_DIR)
  set(intrinsic_test_data_dir "${INTRINSIC_SHARED_DATA_DIR}")
endif()
target_compile_definitions(intrinsic_test_support PRIVATE INTRINSIC_TEST_DATA_DIR="${intrinsic_test_data_dir}")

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
add_subdirectory(tools)

add_test(NAME layering
  COMMAND ${CMAKE_COMMAND} -DSOURCE_DIR=${PROJECT_SOURCE_DIR} -DLAYERS_FILE=${PROJECT_BINARY_DIR}/layers.txt
          -P ${PROJECT_SOURCE_DIR}/cmake/CheckLayering.cmake)
