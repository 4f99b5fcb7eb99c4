intrinsic_add_test(volume block_hash_test)
intrinsic_add_test(volume tsdf_volume_test)
intrinsic_add_test(volume raycast_test)
intrinsic_add_test(volume mesh_test)

# The integration's update has an AVX2 path, taken where the CPU has it, and the baseline (SSE2)
# path: run the volume tests once more on the baseline.
add_test(NAME volume/tsdf_volume_test_baseline_isa COMMAND test_volume_tsdf_volume_test)
set_tests_properties(volume/tsdf_volume_test_baseline_isa PROPERTIES LABELS volume ENVIRONMENT INTRINSIC_BASELINE_ISA=1)
# So have the ray caster's march and Newton steps.
add_test(NAME volume/raycast_test_baseline_isa COMMAND test_volume_raycast_test)
set_tests_properties(volume/raycast_test_baseline_isa PROPERTIES LABELS volume ENVIRONMENT INTRINSIC_BASELINE_ISA=1)
