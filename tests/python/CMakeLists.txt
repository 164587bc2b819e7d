# tests/python: pytest suites run by ctest on Debian's /usr/bin/python3 against the real
# pong-server (each test starts its own on free ports). One ctest per test file.
set(P2P_SYSTEM_PYTHON /usr/bin/python3 CACHE FILEPATH
    "Python with python3-zmq, python3-protobuf, python3-numpy and python3-pytest")

# The binaries each suite needs (the server comes from server/, the tools from client/).
set(P2P_PYTEST_SUITES
    "env:pong-server"
    "cross_client:pong-server,pong-replay"
    "view:pong-server,pong-view"
    "conformance:pong-server,pong-conformance")
set(P2P_PYTEST_VARIABLES pong-server=PONG_SERVER pong-replay=PONG_REPLAY pong-view=PONG_VIEW
                         pong-conformance=PONG_CONFORMANCE)

foreach(suite IN LISTS P2P_PYTEST_SUITES)
  string(REPLACE ":" ";" parts ${suite})
  list(GET parts 0 name)
  list(GET parts 1 needed)
  string(REPLACE "," ";" needed ${needed})
  set(environment PYTHONPATH=${PROJECT_BINARY_DIR}/python PYTHONDONTWRITEBYTECODE=1)
  set(available TRUE)
  foreach(target IN LISTS needed)
    if(NOT TARGET ${target})
      set(available FALSE)
    endif()
    foreach(pair IN LISTS P2P_PYTEST_VARIABLES)
      string(REPLACE "=" ";" pair ${pair})
      list(GET pair 0 pair_target)
      list(GET pair 1 pair_variable)
      if(pair_target STREQUAL target)
        list(APPEND environment ${pair_variable}=$<TARGET_FILE:${target}>)
      endif()
    endforeach()
  endforeach()
  if(NOT available)
    message(STATUS "tests/python: python_${name} needs ${needed}; not registered yet")
    continue()
  endif()
  add_test(NAME python_${name}
           COMMAND ${P2P_SYSTEM_PYTHON} -m pytest -q -p no:cacheprovider
                   ${CMAKE_CURRENT_SOURCE_DIR}/test_${name}.py
           WORKING_DIRECTORY ${CMAKE_CURRENT_SOURCE_DIR})
  set_tests_properties(python_${name} PROPERTIES ENVIRONMENT "${environment}" TIMEOUT 300)
endforeach()
