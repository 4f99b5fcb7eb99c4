intrinsic_add_module(NAME synth
  SOURCES
    geometry.cpp
    albedo.cpp
    lighting.cpp
    scene.cpp
    shader.cpp
    render.cpp
    presets.cpp
    room.cpp
    facade.cpp
    depth_noise.cpp
    collection.cpp
    scene_info.cpp
    writers.cpp
  DEPENDS core io
  PRIVATE_LIBS nlohmann_json::nlohmann_json)
