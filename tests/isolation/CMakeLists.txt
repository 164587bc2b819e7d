# The agent never links the world library or reads ground truth (it learns from pixels).
add_test(NAME Isolation.AgentNeverReachesTheWorld
         COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/check_agent_isolation.sh ${PROJECT_SOURCE_DIR}
                 $<TARGET_FILE:bootstrap_perception> $<TARGET_FILE:bootstrap_learning>
                 $<TARGET_FILE:bootstrap_runtime> $<TARGET_FILE:bootstrap_experiment>)
# Perception and learning see a world only through the agent core's port: no transport, no
# protocol, no image library.
add_test(NAME Isolation.PerceptionIsPure
         COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/check_pure_library.sh
                 $<TARGET_FILE:bootstrap_perception> ${PROJECT_SOURCE_DIR}/agent/perception
                 ${PROJECT_SOURCE_DIR}/agent/core)
add_test(NAME Isolation.LearningIsPure
         COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/check_pure_library.sh
                 $<TARGET_FILE:bootstrap_learning> ${PROJECT_SOURCE_DIR}/agent/learning
                 ${PROJECT_SOURCE_DIR}/agent/core)
