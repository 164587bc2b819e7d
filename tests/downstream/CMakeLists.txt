# A project outside this tree that uses the installed client library, as a lab's own code
# would: find_package(Pong) from CMAKE_PREFIX_PATH, link Pong::client. Built and run by the
# downstream_package test (cmake/PongDeployTests.cmake, tests/downstream/run.sh).
cmake_minimum_required(VERSION 3.25)
project(pong_downstream LANGUAGES CXX)

find_package(Pong 0.1 REQUIRED)

add_executable(pong-downstream main.cc)
target_compile_options(pong-downstream PRIVATE -Wall -Wextra -Werror)
target_link_libraries(pong-downstream PRIVATE Pong::client)
