#!/usr/bin/env bash
# An agent library that must stay pure (perception, learning: only the agent core and common):
# fails (exit 1) naming the offence when the archive references a ZeroMQ, protobuf or OpenCV
# symbol, or a source under one of the folders includes a client, server, protocol, ZeroMQ,
# protobuf or OpenCV header.
# Usage: check_pure_library.sh ARCHIVE SOURCE_DIR...
set -euo pipefail
archive="$1"
shift
name="$(basename "$archive")"
status=0
if nm -C --undefined-only "$archive" | grep -E "zmq_|zmq::|google::protobuf|cv::|pong::" \
  >"/tmp/pure.$$"; then
  echo "FAIL: $name references a transport, protocol or image library symbol:"
  head -5 "/tmp/pure.$$"
  status=1
else
  echo "ok: $name references no ZeroMQ, protobuf, OpenCV or pong:: symbol"
fi
rm -f "/tmp/pure.$$"
if grep -rnE '#include [<"](client/|server/|pong/|zmq|google/protobuf|opencv)' "$@"; then
  echo "FAIL: a source of $name includes a client, server, protocol or library header above"
  status=1
else
  echo "ok: the sources of $name include no client, server, protocol, ZeroMQ, protobuf or OpenCV header"
fi
exit "$status"
