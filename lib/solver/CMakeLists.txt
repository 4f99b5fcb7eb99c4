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
