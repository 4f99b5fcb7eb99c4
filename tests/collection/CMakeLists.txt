intrinsic_add_test(collection matting_laplacian_test)
intrinsic_add_test(collection reflectance_ratios_test)
intrinsic_add_test(collection illumination_solver_test)
intrinsic_add_test(collection pair_sampling_test)
intrinsic_add_test(collection point_normals_test)
intrinsic_add_test(collection point_resampling_test)
intrinsic_add_test(collection ambient_occlusion_test)
intrinsic_add_test(collection lighting_transfer_test)
intrinsic_add_test(collection collection_loader_test)
intrinsic_add_test(collection coherent_decomposition_test)
# Tests a piece of the per-image solver that is not public API.
intrinsic_add_test(collection linear_solver_test)
target_include_directories(test_collection_linear_solver_test PRIVATE ${PROJECT_SOURCE_DIR}/lib/collection)

# Runs the built tool on files the test writes.
if(INTRINSIC_BUILD_TOOLS)
  intrinsic_add_test(collection intrinsic_collection_tool_test LIBS intrinsic_io nlohmann_json::nlohmann_json)
  target_compile_definitions(test_collection_intrinsic_collection_tool_test PRIVATE
    INTRINSIC_COLLECTION_TOOL="$<TARGET_FILE:intrinsic-collection>")
  add_dependencies(test_collection_intrinsic_collection_tool_test intrinsic-collection)
endif()
