# web/: pong-web, the live web view (docs/WEB.md). A part above client/: it uses the client
# library, client/flags, common, proto, keys and metrics' JSON log lines, never server/ or
# agent/.
#
#   gateway.*          the HTTP and WebSocket server (Boost.Beast)
#   feed_hub.*         one stream subscription per watched world, fanned out to its viewers
#   experiment_watcher.*  an experiment's output directory, followed as it grows
#   world_control.*    the worlds pages create and play (--allow-control)
#   world_directory.*  the worlds of every --server, refreshed in the background
#   viewer_queue.*     a viewer's bounded queue (newest frames kept, drops counted)
#   viewer_command.*   the page's commands, parsed and checked
#   frame_message.*    the binary frame message the page draws
#   listen_address.*   --listen and the loopback rule
#   access_token.*     --token-file
#   log.*              pong-web's stderr lines, as text or JSON (--log-format)
#   page/              the page (HTML, JS, CSS), embedded into the binary at build time
set(P2P_WEB_PAGE_FILES
    ${CMAKE_CURRENT_SOURCE_DIR}/page/index.html
    ${CMAKE_CURRENT_SOURCE_DIR}/page/app.js
    ${CMAKE_CURRENT_SOURCE_DIR}/page/style.css)
string(REPLACE ";" "|" P2P_WEB_PAGE_ARG "${P2P_WEB_PAGE_FILES}")
set(P2P_WEB_ASSETS_CC ${CMAKE_CURRENT_BINARY_DIR}/page_assets.cc)
add_custom_command(
  OUTPUT ${P2P_WEB_ASSETS_CC}
  COMMAND ${CMAKE_COMMAND} -DFILES=${P2P_WEB_PAGE_ARG} -DOUT=${P2P_WEB_ASSETS_CC}
          -P ${CMAKE_CURRENT_SOURCE_DIR}/embed_page.cmake
  DEPENDS ${P2P_WEB_PAGE_FILES} ${CMAKE_CURRENT_SOURCE_DIR}/embed_page.cmake
  COMMENT "Embedding the pong-web page"
  VERBATIM)

find_package(OpenSSL REQUIRED)
add_library(pong_web
  access_token.cc
  experiment_watcher.cc
  feed_hub.cc
  frame_message.cc
  gateway.cc
  listen_address.cc
  log.cc
  viewer_command.cc
  viewer_queue.cc
  world_control.cc
  world_directory.cc
  ${P2P_WEB_ASSETS_CC})
add_library(pong::web ALIAS pong_web)
# Under the sanitizers the gateway, the Boost.Beast sessions of two streams (plain and TLS), is
# compiled without optimization: with ASan+UBSan at -O1 this one source takes 135 CPU-s, the
# longest step of a sanitizer build's critical path, and 37 at -O0 (clang-14, 2026-12-24). Its
# tests do not depend on its speed, and the sanitizers check all the same.
if(PONG_SANITIZE)
  set_source_files_properties(gateway.cc PROPERTIES COMPILE_OPTIONS -O0)
endif()
target_link_libraries(pong_web
  PUBLIC pong::client p2p::common Boost::headers Threads::Threads OpenSSL::SSL
  PRIVATE pong::telemetry_protocol pong::metrics cppzmq PkgConfig::ZMQ
          nlohmann_json::nlohmann_json fmt::fmt spdlog::spdlog p2p::warnings)

add_executable(pong-web web_main.cc)
target_link_libraries(pong-web PRIVATE pong::web CLI11::CLI11 fmt::fmt p2p::warnings)
