# tests/style: the formatting gate (clang-format over every tracked C++ file). clang-tidy is
# scripts/lint.sh, run by CI beside the tests (it needs minutes, not seconds).
find_program(P2P_CLANG_FORMAT NAMES clang-format-14 clang-format REQUIRED)
add_test(NAME Style.ClangFormat
         COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/check_format.sh ${P2P_CLANG_FORMAT} ${PROJECT_SOURCE_DIR})
set_tests_properties(Style.ClangFormat PROPERTIES SKIP_RETURN_CODE 77)
