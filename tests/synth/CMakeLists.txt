intrinsic_add_test(synth geometry_test)
intrinsic_add_test(synth albedo_test)
intrinsic_add_test(synth scene_test)
intrinsic_add_test(synth shader_test)
intrinsic_add_test(synth render_test)
intrinsic_add_test(synth presets_test)
intrinsic_add_test(synth depth_noise_test)
intrinsic_add_test(synth collection_test)
intrinsic_add_test(synth writers_test LIBS nlohmann_json::nlohmann_json)

# Runs the built tool into temporary folders.
if(INTRINSIC_BUILD_TOOLS)
  intrinsic_add_test(synth intrinsic_synth_tool_test LIBS intrinsic_io)
  target_compile_definitions(test_synth_intrinsic_synth_tool_test PRIVATE
    INTRINSIC_SYNTH_TOOL="$<TARGET_FILE:intrinsic-synth>")
  add_dependencies(test_synth_intrinsic_synth_tool_test intrinsic-synth)
endif()
