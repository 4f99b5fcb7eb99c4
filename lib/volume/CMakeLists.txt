intrinsic_add_module(NAME volume
  SOURCES
    block_hash.cpp
    tsdf_volume.cpp
    integrate.cpp
    raycast.cpp
    raycast_cells.cpp
    raycast_footprints.cpp
    raycast_splat.cpp
    raycast_solve.cpp
    cube_cases.cpp
    mesh.cpp
  DEPENDS core io)
# The ray caster's normals take square roots lane by lane; without errno they need no check.
set_source_files_properties(raycast_solve.cpp PROPERTIES COMPILE_OPTIONS -fno-math-errno)
