# Sanitizer and fuzzing builds (scripts/sanitize.sh builds and runs both).
#
# PONG_SANITIZE: a comma-separated -fsanitize= list applied to every target of the tree, e.g.
#   address,undefined (GCC or Clang). Any error aborts the process (-fno-sanitize-recover), so
#   a test that triggers undefined behaviour fails instead of printing a warning.
# PONG_FUZZ: builds the libFuzzer targets of tests/fuzz (Clang only). Every target of the tree
#   is then compiled with libFuzzer's coverage instrumentation (-fsanitize=fuzzer-no-link) so
#   that the fuzzers see the coverage of the libraries they exercise (it doubles the cost of the
#   sanitized code, so scripts/sanitize.sh runs the tests in a tree without it), and the
#   sanitizers default to address,undefined.
set(PONG_SANITIZE "" CACHE STRING "Sanitizers for every target (-fsanitize= list, e.g. address,undefined)")
option(PONG_FUZZ "Build the libFuzzer targets of tests/fuzz (Clang only)" OFF)

if(PONG_FUZZ)
  if(NOT CMAKE_CXX_COMPILER_ID STREQUAL "Clang")
    message(FATAL_ERROR "PONG_FUZZ=ON needs Clang with libFuzzer (Debian 12: clang-14 and "
                        "libclang-rt-14-dev; -DCMAKE_CXX_COMPILER=clang++-14), not "
                        "${CMAKE_CXX_COMPILER_ID}")
  endif()
  if(NOT PONG_SANITIZE)
    set(PONG_SANITIZE "address,undefined" CACHE STRING
        "Sanitizers for every target (-fsanitize= list, e.g. address,undefined)" FORCE)
  endif()
  add_compile_options(-fsanitize=fuzzer-no-link)
endif()

if(PONG_SANITIZE)
  # Frame pointers and line tables give ASan's and UBSan's reports readable stacks at little
  # compile-time cost.
  add_compile_options(-fsanitize=${PONG_SANITIZE} -fno-sanitize-recover=all
                      -fno-omit-frame-pointer
                      $<IF:$<CXX_COMPILER_ID:Clang>,-gline-tables-only,-g1>)
  add_link_options(-fsanitize=${PONG_SANITIZE})
  message(STATUS "Sanitizers on every target: ${PONG_SANITIZE}")
endif()
