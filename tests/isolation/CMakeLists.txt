# What the agent's libraries may reach (check_agent_isolation.sh says how each is checked).
# The agent never links the world library or reads ground truth (it learns from pixels).
add_test(NAME Isolation.NoWorldOrGroundTruth
         COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/check_agent_isolation.sh world ${PROJECT_SOURCE_DIR}
                 $<TARGET_FILE:bootstrap_perception> $<TARGET_FILE:bootstrap_learning>
                 $<TARGET_FILE:bootstrap_runtime> $<TARGET_FILE:bootstrap_analysis>
                 $<TARGET_FILE:bootstrap_experiment>)
# Perception and learning see a world only through the agent core's port, and the analysis
# knows episode records only: no transport, protocol, client or image library in any of them.
add_test(NAME Isolation.PurePerception
         COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/check_agent_isolation.sh pure ${PROJECT_SOURCE_DIR}
                 agent/perception $<TARGET_FILE:bootstrap_perception>)
add_test(NAME Isolation.PureLearning
         COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/check_agent_isolation.sh pure ${PROJECT_SOURCE_DIR}
                 agent/learning $<TARGET_FILE:bootstrap_learning> $<TARGET_FILE:learning_test>)
add_test(NAME Isolation.PureAnalysis
         COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/check_agent_isolation.sh pure ${PROJECT_SOURCE_DIR}
                 agent/analysis $<TARGET_FILE:bootstrap_analysis> $<TARGET_FILE:analysis_test>)
# The tree's layering (docs/README.md, "Layout"): no part includes a part above it, and the
# client library's public headers include nothing internal.
add_test(NAME Isolation.Layout
         COMMAND ${P2P_SYSTEM_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/check_layout.py ${PROJECT_SOURCE_DIR})
