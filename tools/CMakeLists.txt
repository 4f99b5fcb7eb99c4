# What every tool shares: error reporting, --threads, progress output.
add_library(intrinsic_tool_common STATIC common/tool_main.cpp common/progress.cpp common/output_folder.cpp)
target_include_directories(intrinsic_tool_common PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(intrinsic_tool_common PUBLIC intrinsic_core CLI11::CLI11 PRIVATE intrinsic_io)
intrinsic_set_warnings(intrinsic_tool_common)

# intrinsic_add_tool(<name> LIBS <modules...>): tools/<name>.cpp -> executable <name>.
function(intrinsic_add_tool name)
  cmake_parse_arguments(T "" "" "LIBS" ${ARGN})
  add_executable(${name} ${name}.cpp)
  target_link_libraries(${name} PRIVATE intrinsic_tool_common ${T_LIBS})
  intrinsic_set_warnings(${name})
  install(TARGETS ${name} RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
endfunction()

intrinsic_add_tool(intrinsic-eval LIBS intrinsic_eval nlohmann_json::nlohmann_json)
intrinsic_add_tool(intrinsic-image LIBS intrinsic_solver intrinsic_io)
intrinsic_add_tool(intrinsic-synth LIBS intrinsic_synth)
intrinsic_add_tool(intrinsic-collection LIBS intrinsic_collection intrinsic_io nlohmann_json::nlohmann_json)
intrinsic_add_tool(intrinsic-rgbd LIBS intrinsic_video intrinsic_io nlohmann_json::nlohmann_json)
