intrinsic_add_module(NAME strokes
  SOURCES
    brush.cpp
    flood_fill.cpp
    projection.cpp
    rasterize.cpp
    stroke_map.cpp
    stroke_table.cpp
  DEPENDS core io volume)
