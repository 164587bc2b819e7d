# Header-only helpers shared by the server and the agent: deterministic RNG, Status/Result,
# CHECK. Nothing here knows about the world, the wire or learning.
add_library(p2p_common INTERFACE)
add_library(p2p::common ALIAS p2p_common)
target_include_directories(p2p_common INTERFACE $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}>)
target_compile_features(p2p_common INTERFACE cxx_std_20)
