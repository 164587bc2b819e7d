# tests/style: the formatting gate (clang-format over every tracked C++ file). clang-tidy is
# scripts/lint.sh, run by CI beside the tests (it needs minutes, not seconds). The main job's
# packages (scripts/install-deps.sh --main) leave clang-format out; there the gate is not
# registered, and configure says so. The full set (scripts/test.sh, CI) has it.
find_program(P2P_CLANG_FORMAT NAMES clang-format-14 clang-format)
if(P2P_CLANG_FORMAT)
  add_test(NAME Style.ClangFormat
           COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/check_format.sh ${P2P_CLANG_FORMAT}
                   ${PROJECT_SOURCE_DIR})
  set_tests_properties(Style.ClangFormat PROPERTIES SKIP_RETURN_CODE 77)
else()
  message(STATUS "clang-format not found: the Style.ClangFormat test is not registered "
                 "(scripts/install-deps.sh installs it)")
endif()
