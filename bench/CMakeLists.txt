find_package(benchmark REQUIRED)

add_executable(bench_eval eval_bench.cpp)
target_link_libraries(bench_eval PRIVATE intrinsic_eval benchmark::benchmark_main)
intrinsic_set_warnings(bench_eval)

# A plain program (ours beside the peers in bench/run_reconstruction_bench.sh), not Google Benchmark:
# it reports medians over the frames of real and rendered sequences.
add_executable(reconstruction_bench reconstruction_bench.cpp)
target_link_libraries(reconstruction_bench PRIVATE intrinsic_tracking intrinsic_io CLI11::CLI11
                                                   nlohmann_json::nlohmann_json)
intrinsic_set_warnings(reconstruction_bench)
