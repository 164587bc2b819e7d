# pong::common (p2p::common), header-only helpers shared by every part: deterministic RNG,
# Status/Result, CHECK, the packed binary frame. Nothing here knows about the world, the wire or
# learning. Public headers are include/pong/common/ (installed, included as
# <pong/common/...>); process_stats.h, the /proc reader of the tools and tests, is internal.
# Every target that links it also reaches internal headers by their path from the source root
# ("server/world/world.h"), never installed.
add_library(p2p_common INTERFACE)
add_library(p2p::common ALIAS p2p_common)
target_include_directories(p2p_common INTERFACE
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
  $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}>)
target_compile_features(p2p_common INTERFACE cxx_std_20)
