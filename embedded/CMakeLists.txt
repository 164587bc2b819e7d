# A pong-server on a thread of the calling process, over inproc:// in a client Context: the
# composition bootstrap-agent chooses when it is given no --server, and pong-bench's embedded
# rows. It joins the two sides, so it sits above both: it implements the client's embedding
# seam (client/embedding/) with the server library. Its users see only pong::client types; the
# server library stays private.
add_library(pong_embedded_server embedded_server.cc)
add_library(pong::embedded_server ALIAS pong_embedded_server)
target_link_libraries(pong_embedded_server
  PUBLIC pong::client p2p::common
  PRIVATE pong::server cppzmq PkgConfig::ZMQ fmt::fmt p2p::warnings)
