# The agent never links the world library or reads ground truth (it learns from pixels).
add_test(NAME AgentIsolation.AgentLibrariesNeverReachTheWorldOrGroundTruth
         COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/check_agent_isolation.sh ${PROJECT_SOURCE_DIR}
                 $<TARGET_FILE:bootstrap_perception> $<TARGET_FILE:bootstrap_learning>
                 $<TARGET_FILE:bootstrap_runtime> $<TARGET_FILE:bootstrap_experiment>)
