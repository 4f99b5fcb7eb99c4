intrinsic_add_module(NAME solver
  SOURCES
    baselines.cpp
    intrinsic_energy.cpp
    intrinsic_options.cpp
    intrinsic_problem.cpp
    intrinsic_solver.cpp
    log_layers.cpp
    quadratic_system.cpp
    schwarz_sweep.cpp
    stroke_guided.cpp
  DEPENDS core strokes)
# The solver's inner loops use `omp simd` reductions (vectorised, still deterministic).
target_compile_options(intrinsic_solver PRIVATE -fopenmp-simd)
# Clang 14 leaves the reductions in schwarz_sweep.cpp's tile kernels scalar and warns for each
# instance of solve_tile; the result is the same, only slower.
target_compile_options(intrinsic_solver PRIVATE $<$<CXX_COMPILER_ID:Clang>:-Wno-pass-failed>)
