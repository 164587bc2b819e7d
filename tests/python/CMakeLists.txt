# tests/python: pytest suites run by ctest on Debian's /usr/bin/python3 against the real
# pong-server (each test starts its own on free ports). One ctest per test file; the
# environment names the binaries each suite runs and puts <build>/python on PYTHONPATH.
# P2P_SYSTEM_PYTHON (Debian's /usr/bin/python3) is set in client/python/CMakeLists.txt.

set(P2P_PYTEST_ENVIRONMENT
    PYTHONPATH=${PROJECT_BINARY_DIR}/python
    PYTHONDONTWRITEBYTECODE=1
    PONG_SERVER=$<TARGET_FILE:pong-server>
    PONG_REPLAY=$<TARGET_FILE:pong-replay>
    PONG_CONFORMANCE=$<TARGET_FILE:pong-conformance>
    PONG_KEYGEN=$<TARGET_FILE:pong-keygen>
    PONG_RECORD=$<TARGET_FILE:pong-record>
    PONG_DATASET=$<TARGET_FILE:pong-dataset>
    BOOTSTRAP_AGENT=$<TARGET_FILE:bootstrap-agent>)
set(P2P_PYTEST_SUITES env frames vector_env row_delta cross_client conformance curve datasets
                      dataset_experiments)
# pong-view's suite where it is built (OpenCV found, client/view/CMakeLists.txt).
if(TARGET pong-view)
  list(APPEND P2P_PYTEST_ENVIRONMENT PONG_VIEW=$<TARGET_FILE:pong-view>)
  list(APPEND P2P_PYTEST_SUITES view)
endif()

foreach(suite ${P2P_PYTEST_SUITES})
  add_test(NAME python_${suite}
           COMMAND ${P2P_SYSTEM_PYTHON} -m pytest -q -rs -p no:cacheprovider
                   ${CMAKE_CURRENT_SOURCE_DIR}/test_${suite}.py
           WORKING_DIRECTORY ${CMAKE_CURRENT_SOURCE_DIR})
  set_tests_properties(python_${suite} PROPERTIES ENVIRONMENT "${P2P_PYTEST_ENVIRONMENT}"
                       TIMEOUT 300)
endforeach()

# The frame, vector env and ROW_DELTA suites once more without the compiled parts (PONG_CLIENT_NATIVE=0,
# client/python/pong_client/_native.py): the path where libpong_client_native.so is absent,
# frames decoded by numpy and Batch replies read by pong_pb2.
add_test(NAME python_frames_numpy
         COMMAND ${P2P_SYSTEM_PYTHON} -m pytest -q -p no:cacheprovider
                 ${CMAKE_CURRENT_SOURCE_DIR}/test_frames.py
                 ${CMAKE_CURRENT_SOURCE_DIR}/test_vector_env.py
                 ${CMAKE_CURRENT_SOURCE_DIR}/test_row_delta.py
         WORKING_DIRECTORY ${CMAKE_CURRENT_SOURCE_DIR})
set_tests_properties(python_frames_numpy PROPERTIES
                     ENVIRONMENT "${P2P_PYTEST_ENVIRONMENT};PONG_CLIENT_NATIVE=0" TIMEOUT 300)
