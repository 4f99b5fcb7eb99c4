intrinsic_add_test(eval mse_test)
intrinsic_add_test(eval lmse_test)
intrinsic_add_test(eval whdr_test)
intrinsic_add_test(eval error_statistics_test)
intrinsic_add_test(eval temporal_stability_test)
intrinsic_add_test(eval cross_view_coherence_test)
intrinsic_add_test(eval decomposition_errors_test)

# Runs the built tool on files the test writes.
if(INTRINSIC_BUILD_TOOLS)
  intrinsic_add_test(eval intrinsic_eval_tool_test LIBS intrinsic_io nlohmann_json::nlohmann_json)
  target_compile_definitions(test_eval_intrinsic_eval_tool_test PRIVATE
    INTRINSIC_EVAL_TOOL="$<TARGET_FILE:intrinsic-eval>")
  add_dependencies(test_eval_intrinsic_eval_tool_test intrinsic-eval)
endif()
