# bootstrap::core: the agent's own vocabulary, header-only: the one Action, the PixelWorld
# port every world is reached through, the Perceiver contract between perception and
# learning, and the EpisodeRecord of what an episode achieved. Depends on p2p::common only.
add_library(bootstrap_core INTERFACE)
add_library(bootstrap::core ALIAS bootstrap_core)
target_link_libraries(bootstrap_core INTERFACE p2p::common)
