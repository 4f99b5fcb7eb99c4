intrinsic_add_module(NAME video
  SOURCES
    intrinsic_video.cpp
    offline.cpp
    video_summary.cpp
  DEPENDS core io volume tracking strokes solver)
