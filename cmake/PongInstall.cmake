# `cmake --install`: the binaries, the client library with its public headers, pong.proto, the
# systemd unit, and the CMake package Pong (find_package(Pong) then link Pong::client).
# Components: Server (pong-server, pong-keygen and the unit), Agent (bootstrap-agent and the tools,
# pong-record and pong-dataset among them), Dev (the client library, its headers and CMake
# package), Python (the pong_client package, its datasets module included, with the generated
# pong.v1 messages); cmake/PongPackaging.cmake makes one Debian package of each.
include(GNUInstallDirs)
include(CMakePackageConfigHelpers)

# Installed headers keep the paths the sources include them by, every one under pong/:
# <pong/client/client.h>, <pong/common/status.h>, <pong/keys/curve_key.h>, <pong/v1/pong.pb.h>.
set(PONG_INSTALL_INCLUDEDIR ${CMAKE_INSTALL_INCLUDEDIR})
set(PONG_INSTALL_CMAKEDIR ${CMAKE_INSTALL_LIBDIR}/cmake/Pong)

install(TARGETS pong-server pong-keygen RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR} COMPONENT Server)
install(TARGETS bootstrap-agent pong-web pong-conformance pong-replay pong-record pong-dataset
        RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR} COMPONENT Agent)
if(TARGET pong-view)  # built where OpenCV is found (client/view/CMakeLists.txt)
  install(TARGETS pong-view RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR} COMPONENT Agent)
endif()

# The Python client as the build assembles it in <build>/python (client/python/CMakeLists.txt):
# pong_client (env, vector env, datasets, the compiled libpong_client_native.so) and the
# generated pong.v1 and pong.telemetry.v1 messages, where Debian's python3 finds packages.
install(DIRECTORY ${PROJECT_BINARY_DIR}/python/
        DESTINATION lib/python3/dist-packages COMPONENT Python
        PATTERN __pycache__ EXCLUDE)

# The client library is static; its private dependencies (ZeroMQ, fmt) are link-only
# entries of the exported targets, and PongConfig.cmake finds them. p2p_warnings is one of
# those entries (it carries no link input), so it is exported too.
set_target_properties(pong_client PROPERTIES EXPORT_NAME client)
set_target_properties(pong_protocol PROPERTIES EXPORT_NAME protocol)
set_target_properties(pong_keys PROPERTIES EXPORT_NAME keys)
set_target_properties(p2p_common PROPERTIES EXPORT_NAME common)
set_target_properties(p2p_warnings PROPERTIES EXPORT_NAME warnings)
install(TARGETS pong_client pong_keys pong_protocol p2p_common p2p_warnings
        EXPORT PongTargets
        ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR} COMPONENT Dev
        INCLUDES DESTINATION ${PONG_INSTALL_INCLUDEDIR})

# Each part's include/ folder holds exactly its public headers.
install(DIRECTORY client/include/pong common/include/pong keys/include/pong
        DESTINATION ${PONG_INSTALL_INCLUDEDIR} COMPONENT Dev)
install(FILES ${PROJECT_BINARY_DIR}/proto/gen/pong/v1/pong.pb.h proto/pong/v1/action_codec.h
        proto/pong/v1/error_codes.h
        DESTINATION ${PONG_INSTALL_INCLUDEDIR}/pong/v1 COMPONENT Dev)
install(FILES proto/pong/v1/pong.proto
        DESTINATION ${CMAKE_INSTALL_DATADIR}/pong/proto/pong/v1 COMPONENT Dev)

install(EXPORT PongTargets NAMESPACE Pong:: DESTINATION ${PONG_INSTALL_CMAKEDIR}
        COMPONENT Dev)
configure_package_config_file(cmake/PongConfig.cmake.in
                              ${PROJECT_BINARY_DIR}/cmake/PongConfig.cmake
                              INSTALL_DESTINATION ${PONG_INSTALL_CMAKEDIR})
write_basic_package_version_file(${PROJECT_BINARY_DIR}/cmake/PongConfigVersion.cmake
                                 COMPATIBILITY SameMinorVersion)
install(FILES ${PROJECT_BINARY_DIR}/cmake/PongConfig.cmake
              ${PROJECT_BINARY_DIR}/cmake/PongConfigVersion.cmake
        DESTINATION ${PONG_INSTALL_CMAKEDIR} COMPONENT Dev)

# The systemd unit names pong-server by its installed path, known at install time only (a
# package installs under /usr whatever prefix the build was configured with), so it is
# configured straight into its destination: concurrent installs share no file.
string(CONFIGURE [[
set(PONG_BINDIR "${CMAKE_INSTALL_PREFIX}/@CMAKE_INSTALL_BINDIR@")
set(unit "$ENV{DESTDIR}${CMAKE_INSTALL_PREFIX}/lib/systemd/system/pong-server.service")
message(STATUS "Installing: ${unit}")
configure_file("@PROJECT_SOURCE_DIR@/deploy/systemd/pong-server.service.in" "${unit}" @ONLY)
list(APPEND CMAKE_INSTALL_MANIFEST_FILES "${unit}")
]] PONG_UNIT_INSTALL @ONLY)
install(CODE "${PONG_UNIT_INSTALL}" COMPONENT Server)
