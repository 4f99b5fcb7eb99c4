intrinsic_add_test(solver quadratic_system_test)
target_include_directories(test_solver_quadratic_system_test PRIVATE ${PROJECT_SOURCE_DIR}/lib/solver)
# The sweep's tile solve has an AVX2 path and a baseline (SSE2) one: run its tests on the baseline
# too (the test also compares the two paths in one process).
add_test(NAME solver/quadratic_system_test_baseline_isa COMMAND test_solver_quadratic_system_test)
set_tests_properties(solver/quadratic_system_test_baseline_isa PROPERTIES LABELS solver ENVIRONMENT INTRINSIC_BASELINE_ISA=1)
intrinsic_add_test(solver albedo_normalisation_test)
target_include_directories(test_solver_albedo_normalisation_test PRIVATE ${PROJECT_SOURCE_DIR}/lib/solver)

find_package(Ceres 2.0 REQUIRED)
intrinsic_add_test(solver ceres_reference_test LIBS Ceres::ceres)
intrinsic_add_test(solver intrinsic_energy_test)
intrinsic_add_test(solver intrinsic_solver_test)
intrinsic_add_test(solver baselines_test)
intrinsic_add_test(solver stroke_guided_test)

# Runs the built tool on images the test writes.
if(INTRINSIC_BUILD_TOOLS)
  intrinsic_add_test(solver intrinsic_image_tool_test LIBS intrinsic_io)
  target_compile_definitions(test_solver_intrinsic_image_tool_test PRIVATE
    INTRINSIC_IMAGE_TOOL="$<TARGET_FILE:intrinsic-image>")
  add_dependencies(test_solver_intrinsic_image_tool_test intrinsic-image)
endif()
