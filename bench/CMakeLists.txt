find_package(benchmark REQUIRED)

add_executable(bench_eval eval_bench.cpp)
target_link_libraries(bench_eval PRIVATE intrinsic_eval benchmark::benchmark_main)
intrinsic_set_warnings(bench_eval)
