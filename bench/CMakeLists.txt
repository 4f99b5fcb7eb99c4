find_package(benchmark REQUIRED)

add_executable(bench_eval eval_bench.cpp)
target_link_libraries(bench_eval PRIVATE intrinsic_eval benchmark::benchmark_main)
intrinsic_set_warnings(bench_eval)

add_executable(bench_intrinsic_image intrinsic_image_bench.cpp)
target_link_libraries(bench_intrinsic_image PRIVATE intrinsic_solver intrinsic_eval intrinsic_io)
intrinsic_set_warnings(bench_intrinsic_image)

add_executable(bench_intrinsic_speed intrinsic_speed_bench.cpp)
target_link_libraries(bench_intrinsic_speed PRIVATE intrinsic_solver intrinsic_io)
intrinsic_set_warnings(bench_intrinsic_speed)

add_executable(bench_intrinsic_strokes intrinsic_strokes_bench.cpp)
target_link_libraries(bench_intrinsic_strokes PRIVATE intrinsic_solver intrinsic_eval intrinsic_io)
intrinsic_set_warnings(bench_intrinsic_strokes)

add_executable(bench_synth_render synth_render_bench.cpp)
target_link_libraries(bench_synth_render PRIVATE intrinsic_synth benchmark::benchmark_main)
intrinsic_set_warnings(bench_synth_render)

add_executable(bench_collection_kernels collection_kernels_bench.cpp)
target_link_libraries(bench_collection_kernels PRIVATE intrinsic_collection benchmark::benchmark_main)
target_include_directories(bench_collection_kernels PRIVATE ${PROJECT_SOURCE_DIR}/lib/collection)
intrinsic_set_warnings(bench_collection_kernels)

add_executable(bench_collection collection_bench.cpp)
target_link_libraries(bench_collection PRIVATE intrinsic_collection intrinsic_solver intrinsic_eval intrinsic_synth intrinsic_io)
intrinsic_set_warnings(bench_collection)

# A plain program (ours beside the peers in bench/run_reconstruction_bench.sh), not Google Benchmark:
# it reports medians over the frames of real and rendered sequences.
add_executable(reconstruction_bench reconstruction_bench.cpp)
target_link_libraries(reconstruction_bench PRIVATE intrinsic_tracking intrinsic_io CLI11::CLI11
                                                   nlohmann_json::nlohmann_json)
intrinsic_set_warnings(reconstruction_bench)

# The intrinsic video on the rendered room: stability, albedo errors, strokes, stage timings.
add_executable(video_bench video_bench.cpp)
target_link_libraries(video_bench PRIVATE intrinsic_video intrinsic_eval intrinsic_io CLI11::CLI11
                                          nlohmann_json::nlohmann_json)
intrinsic_set_warnings(video_bench)
