intrinsic_add_module(NAME collection
  SOURCES
    ambient_occlusion.cpp
    coherent_decomposition.cpp
    grid_stencil.cpp
    collection_loader.cpp
    illumination_solver.cpp
    image_system.cpp
    incomplete_cholesky.cpp
    lighting_transfer.cpp
    linear_solver.cpp
    matting_laplacian.cpp
    pair_sampling.cpp
    photo_collection.cpp
    point_normals.cpp
    point_resampling.cpp
    reflectance_ratios.cpp
  DEPENDS core io solver
  PUBLIC_LIBS Eigen3::Eigen
  PRIVATE_LIBS IntrinsicDeps::cholmod IntrinsicDeps::flann)
