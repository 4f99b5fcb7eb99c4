intrinsic_add_test(tracking icp_test)
# ICP's accumulation has an AVX2 path and a baseline (SSE2) one: run the ICP tests on both.
add_test(NAME tracking/icp_test_baseline_isa COMMAND test_tracking_icp_test)
set_tests_properties(tracking/icp_test_baseline_isa PROPERTIES LABELS tracking ENVIRONMENT INTRINSIC_BASELINE_ISA=1)
intrinsic_add_test(tracking reconstruction_test)

# Runs the built tool on a sequence the test writes.
if(INTRINSIC_BUILD_TOOLS)
  intrinsic_add_test(tracking intrinsic_rgbd_tool_test LIBS intrinsic_io nlohmann_json::nlohmann_json)
  target_compile_definitions(test_tracking_intrinsic_rgbd_tool_test PRIVATE
    INTRINSIC_RGBD_TOOL="$<TARGET_FILE:intrinsic-rgbd>")
  add_dependencies(test_tracking_intrinsic_rgbd_tool_test intrinsic-rgbd)
endif()
