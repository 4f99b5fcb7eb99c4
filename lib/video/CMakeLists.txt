intrinsic_add_module(NAME video
  SOURCES
    intrinsic_video.cpp
  DEPENDS core io volume tracking strokes solver)
