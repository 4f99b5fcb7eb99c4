intrinsic_add_module(NAME volume
  SOURCES
    block_hash.cpp
    tsdf_volume.cpp
    integrate.cpp
    raycast.cpp
    cube_cases.cpp
    mesh.cpp
  DEPENDS core io)
