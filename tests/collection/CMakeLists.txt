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
intrinsic_add_test(collection point_terms_test)
target_include_directories(test_collection_point_terms_test PRIVATE ${PROJECT_SOURCE_DIR}/lib/collection)
intrinsic_add_test(collection image_system_test)
target_include_directories(test_collection_image_system_test PRIVATE ${PROJECT_SOURCE_DIR}/lib/collection)
# The stencil product has an AVX2 path, taken where the CPU has it, and the baseline (SSE2)
# path: run the solver tests once more on the baseline.
foreach(test linear_solver_test illumination_solver_test)
  add_test(NAME collection/${test}_baseline_isa COMMAND test_collection_${test})
  set_tests_properties(collection/${test}_baseline_isa PROPERTIES LABELS collection ENVIRONMENT INTRINSIC_BASELINE_ISA=1)
endforeach()

# Runs the built tool on files the test writes.
if(INTRINSIC_BUILD_TOOLS)
  intrinsic_add_test(collection intrinsic_collection_tool_test LIBS intrinsic_io nlohmann_json::nlohmann_json)
  target_compile_definitions(test_collection_intrinsic_collection_tool_test PRIVATE
    INTRINSIC_COLLECTION_TOOL="$<TARGET_FILE:intrinsic-collection>")
  add_dependencies(test_collection_intrinsic_collection_tool_test intrinsic-collection)
endif()

# CHOLMOD runs on whichever BLAS the system provides, and the photos' threads call it at once:
# run the tests that factorise once more against each BLAS library installed among Debian's
# alternatives (single-threaded OpenBLAS needs the calls to take turns; see linear_solver.cpp).
foreach(blas atlas openblas-serial openblas-pthread openblas-openmp)
  set(blas_dir /usr/lib/${CMAKE_LIBRARY_ARCHITECTURE}/${blas})
  if(CMAKE_LIBRARY_ARCHITECTURE AND EXISTS ${blas_dir}/libblas.so.3)
    foreach(test linear_solver_test illumination_solver_test)
      add_test(NAME collection/${test}_blas_${blas} COMMAND test_collection_${test})
      set_tests_properties(collection/${test}_blas_${blas} PROPERTIES LABELS collection
                           ENVIRONMENT "LD_LIBRARY_PATH=${blas_dir}")
    endforeach()
  endif()
endforeach()
