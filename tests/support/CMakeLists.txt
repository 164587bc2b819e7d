# Test support: starts the real pong-server binary for networked tests.
add_library(pong_test_support server_process.cc)
add_library(pong::test_support ALIAS pong_test_support)
target_link_libraries(pong_test_support PUBLIC p2p::common
                      PRIVATE fmt::fmt nlohmann_json::nlohmann_json p2p::warnings)
target_compile_definitions(pong_test_support PRIVATE
                           PONG_SERVER_BINARY="$<TARGET_FILE:pong-server>")
add_dependencies(pong_test_support pong-server)
