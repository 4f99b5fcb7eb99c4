# The API examples (docs/api.md), built and run by the test suite so that they cannot rot: ctest
# renders small inputs with intrinsic-synth first (the fixture), then runs each example on them.
foreach(example single_image rgbd_video photo_collection)
  add_executable(example_${example} ${example}.cpp)
  target_link_libraries(example_${example} PRIVATE Intrinsic::intrinsic)
  intrinsic_set_warnings(example_${example})
endforeach()

set(data ${CMAKE_CURRENT_BINARY_DIR}/data)
add_test(NAME examples/render_inputs
  COMMAND ${CMAKE_COMMAND} -E env
    sh -c "$<TARGET_FILE:intrinsic-synth> rgbd -o ${data}/room --frames 4 --size 160x120 --force && \
$<TARGET_FILE:intrinsic-synth> collection -o ${data}/facade --views 6 --size 160x120 --force")
set_tests_properties(examples/render_inputs PROPERTIES FIXTURES_SETUP example_inputs LABELS examples)

add_test(NAME examples/single_image
  COMMAND example_single_image ${data}/room/rgb/1700000000.000000.png ${data}/single_image.exr)
add_test(NAME examples/rgbd_video COMMAND example_rgbd_video ${data}/room ${data}/room_mesh.ply)
add_test(NAME examples/photo_collection
  COMMAND example_photo_collection ${data}/facade/sparse ${data}/facade/images ${data}/facade_layers)
set_tests_properties(examples/single_image examples/rgbd_video examples/photo_collection
  PROPERTIES FIXTURES_REQUIRED example_inputs LABELS examples)
