# The bad-input matrix (docs/bad-input.md): every tool run on broken inputs, as a user would run
# it. The tools' paths are compiled in; the test needs them built first.
if(INTRINSIC_BUILD_TOOLS)
  add_executable(test_tools_bad_input_matrix_test bad_input_matrix_test.cpp)
  target_link_libraries(test_tools_bad_input_matrix_test PRIVATE intrinsic_io intrinsic_test_support
                                                                 GTest::gtest_main)
  intrinsic_set_warnings(test_tools_bad_input_matrix_test)
  target_compile_definitions(test_tools_bad_input_matrix_test PRIVATE
    INTRINSIC_IMAGE_TOOL="$<TARGET_FILE:intrinsic-image>"
    INTRINSIC_RGBD_TOOL="$<TARGET_FILE:intrinsic-rgbd>"
    INTRINSIC_COLLECTION_TOOL="$<TARGET_FILE:intrinsic-collection>"
    INTRINSIC_EVAL_TOOL="$<TARGET_FILE:intrinsic-eval>"
    INTRINSIC_SYNTH_TOOL="$<TARGET_FILE:intrinsic-synth>"
    INTRINSIC_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
  add_dependencies(test_tools_bad_input_matrix_test
                   intrinsic-image intrinsic-rgbd intrinsic-collection intrinsic-eval intrinsic-synth)
  add_test(NAME tools/bad_input_matrix_test COMMAND test_tools_bad_input_matrix_test)
  set_tests_properties(tools/bad_input_matrix_test PROPERTIES LABELS tools)
endif()

# The tools that write an output folder, stopped by a real signal partway (SIGINT, SIGTERM, SIGHUP).
if(INTRINSIC_BUILD_TOOLS)
  add_executable(test_tools_stop_signal_test stop_signal_test.cpp)
  target_link_libraries(test_tools_stop_signal_test PRIVATE intrinsic_test_support GTest::gtest_main)
  intrinsic_set_warnings(test_tools_stop_signal_test)
  target_compile_definitions(test_tools_stop_signal_test PRIVATE
    INTRINSIC_RGBD_TOOL="$<TARGET_FILE:intrinsic-rgbd>"
    INTRINSIC_COLLECTION_TOOL="$<TARGET_FILE:intrinsic-collection>"
    INTRINSIC_SYNTH_TOOL="$<TARGET_FILE:intrinsic-synth>")
  add_dependencies(test_tools_stop_signal_test intrinsic-rgbd intrinsic-collection intrinsic-synth)
  add_test(NAME tools/stop_signal_test COMMAND test_tools_stop_signal_test)
  set_tests_properties(tools/stop_signal_test PROPERTIES LABELS tools)
endif()
