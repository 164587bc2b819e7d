# bootstrap::learning - discovery (DERIV/DIFF), qualitative state, Sarsa(lambda), tile coding,
# representation refinement and the agents built from them. Reads no frame itself and knows
# nothing of the wire or the world: its episodes run on a PixelWorld seen through a Perceiver
# (agent/core), as surface variables (learning::Environment).
add_library(bootstrap_learning
  derived_variables.cc
  episode.cc
  index_hash_table.cc
  landmark_agent.cc
  landmarks.cc
  linear_sarsa_agent.cc
  perceived_world.cc
  qualitative.cc
  qualitative_feature_set.cc
  qualitative_agent.cc
  random_agent.cc
  refinement.cc
  variable.cc
  sarsa_lambda.cc
  tile_coder.cc
  tile_coding_agent.cc
  weight_transfer.cc)
add_library(bootstrap::learning ALIAS bootstrap_learning)
# Eigen is PUBLIC: sarsa_lambda.h holds the weights and traces as Eigen arrays.
target_link_libraries(bootstrap_learning PUBLIC bootstrap::core p2p::common Eigen3::Eigen
                      PRIVATE p2p::warnings)
