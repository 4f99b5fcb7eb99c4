intrinsic_add_module(NAME strokes
  SOURCES
    rasterize.cpp
    stroke_map.cpp
  DEPENDS core io)
