# Tests of the deployment paths: the installed CMake package used by a downstream project,
# and the Debian packages CPack makes.
find_program(PONG_BASH bash REQUIRED)
add_test(NAME downstream_package
         COMMAND ${PONG_BASH} ${PROJECT_SOURCE_DIR}/tests/downstream/run.sh
                 ${PROJECT_SOURCE_DIR} ${PROJECT_BINARY_DIR})
set_tests_properties(downstream_package PROPERTIES TIMEOUT 300 LABELS deploy)
add_test(NAME debian_packages
         COMMAND ${PONG_BASH} ${PROJECT_SOURCE_DIR}/deploy/debian/test.sh ${PROJECT_BINARY_DIR})
set_tests_properties(debian_packages PROPERTIES TIMEOUT 600 LABELS deploy)
# Both check pong-view where it is built (OpenCV found, client/view/CMakeLists.txt), and that
# nothing needs OpenCV where it is not.
if(TARGET pong-view)
  set_tests_properties(downstream_package debian_packages PROPERTIES ENVIRONMENT PONG_WITH_VIEWER=1)
else()
  set_tests_properties(downstream_package debian_packages PROPERTIES ENVIRONMENT PONG_WITH_VIEWER=0)
endif()
