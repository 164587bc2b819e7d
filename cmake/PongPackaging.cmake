# CPack: one Debian package per install component (cmake/PongInstall.cmake).
#   pong-server         pong-server, pong-keygen and the systemd unit
#   bootstrap-agent     bootstrap-agent, pong-view, pong-conformance, pong-replay
#   libpong-client-dev  the static client library, its headers, pong.proto, the CMake package
# Runtime dependencies of the binaries come from dpkg-shlibdeps (dpkg-dev); the -dev package
# names the -dev packages its CMake package finds. `cpack` in the build tree writes them.
set(CPACK_GENERATOR DEB)
set(CPACK_PACKAGE_NAME pong)
set(CPACK_PACKAGE_VERSION ${PROJECT_VERSION})
set(CPACK_PACKAGE_VENDOR "Pixels to Policies")
set(CPACK_PACKAGE_CONTACT "Pixels to Policies maintainers <p2p@localhost>")
set(CPACK_PACKAGE_DESCRIPTION_SUMMARY "Pong world service and a bootstrapping agent learning from pixels")
set(CPACK_PACKAGING_INSTALL_PREFIX /usr)
set(CPACK_COMPONENTS_ALL Server Agent Dev Python)
set(CPACK_DEB_COMPONENT_INSTALL ON)
set(CPACK_DEBIAN_FILE_NAME DEB-DEFAULT)
set(CPACK_DEBIAN_PACKAGE_SHLIBDEPS ON)
set(CPACK_DEBIAN_PACKAGE_SECTION science)
set(CPACK_DEBIAN_PACKAGE_PRIORITY optional)

set(CPACK_DEBIAN_SERVER_PACKAGE_NAME pong-server)
set(CPACK_COMPONENT_SERVER_DESCRIPTION
    "Pong world server (pong.v1 over ZeroMQ and protobuf)\n Hosts pixel-level Pong worlds for many clients and streams frames to spectators.\n Ships a sandboxed systemd unit, pong-server.service, listening on loopback.")

set(CPACK_DEBIAN_AGENT_PACKAGE_NAME bootstrap-agent)
set(CPACK_DEBIAN_AGENT_PACKAGE_RECOMMENDS gnuplot-nox)
set(CPACK_COMPONENT_AGENT_DESCRIPTION
    "Bootstrapping agent that learns Pong from pixels, and pong.v1 tools\n bootstrap-agent (perceive, train, experiment, merge; plots need gnuplot),\n pong-view (spectator, recorder), pong-conformance, pong-replay, and pong-record and\n pong-dataset (Minari-layout HDF5 datasets: record, replay check, ground truth, merge).")

set(CPACK_DEBIAN_DEV_PACKAGE_NAME libpong-client-dev)
set(CPACK_DEBIAN_DEV_PACKAGE_SECTION libdevel)
set(CPACK_DEBIAN_DEV_PACKAGE_DEPENDS
    "libprotobuf-dev, protobuf-compiler, libzmq3-dev, cppzmq-dev, libfmt-dev, pkg-config")
set(CPACK_COMPONENT_DEV_DESCRIPTION
    "C++ client library of pong.v1 (development files)\n Static Pong::client with its public headers, pong.proto and the CMake package\n Pong: find_package(Pong REQUIRED) and link Pong::client.")

set(CPACK_DEBIAN_PYTHON_PACKAGE_NAME python3-pong-client)
set(CPACK_DEBIAN_PYTHON_PACKAGE_SECTION python)
set(CPACK_DEBIAN_PYTHON_PACKAGE_DEPENDS "python3, python3-zmq, python3-protobuf, python3-numpy")
set(CPACK_DEBIAN_PYTHON_PACKAGE_RECOMMENDS python3-h5py)
set(CPACK_COMPONENT_PYTHON_DESCRIPTION
    "Python client of pong.v1: Gymnasium environments and Minari-layout datasets\n pong_client: Client, PongEnv, PongVectorEnv, and pong_client.datasets (load, iterate\n and record episodes; needs python3-h5py), with the generated pong.v1 messages.")

include(CPack)
