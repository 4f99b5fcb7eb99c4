intrinsic_add_test(solver quadratic_system_test)
target_include_directories(test_solver_quadratic_system_test PRIVATE ${PROJECT_SOURCE_DIR}/lib/solver)

find_package(Ceres 2.0 REQUIRED)
intrinsic_add_test(solver ceres_reference_test LIBS Ceres::ceres)
intrinsic_add_test(solver intrinsic_energy_test)
intrinsic_add_test(solver intrinsic_solver_test)
intrinsic_add_test(solver baselines_test)
