intrinsic_add_module(NAME tracking
  SOURCES
    source_pyramid.cpp
    icp.cpp
    reconstruction.cpp
  DEPENDS core volume)
