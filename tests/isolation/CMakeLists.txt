# The agent never links the world library or reads ground truth (it learns from pixels).
add_test(NAME AgentIsolation.NoWorldOrGroundTruth
         COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/check_agent_isolation.sh world ${PROJECT_SOURCE_DIR}
                 $<TARGET_FILE:bootstrap_perception> $<TARGET_FILE:bootstrap_learning>
                 $<TARGET_FILE:bootstrap_runtime> $<TARGET_FILE:bootstrap_analysis>
                 $<TARGET_FILE:bootstrap_experiment>)
# The analysis needs no transport or vision: no ZeroMQ, protobuf or OpenCV, no client or
# server header. analysis_test links bootstrap::analysis alone.
add_test(NAME AgentIsolation.AnalysisWithoutTransport
         COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/check_agent_isolation.sh analysis
                 ${PROJECT_SOURCE_DIR} $<TARGET_FILE:bootstrap_analysis>
                 $<TARGET_FILE:analysis_test>)
