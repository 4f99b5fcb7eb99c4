intrinsic_add_module(NAME eval
  SOURCES
    cross_view_coherence.cpp
    decomposition_errors.cpp
    error_statistics.cpp
    image_pair.cpp
    lmse.cpp
    log_offsets.cpp
    mse.cpp
    temporal_stability.cpp
    whdr.cpp
  DEPENDS core io
  PRIVATE_LIBS nlohmann_json::nlohmann_json)
