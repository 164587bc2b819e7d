#!/usr/bin/env bash
# The downstream_package test: installs this build into a fresh prefix, builds
# tests/downstream against it (find_package(Pong), Pong::client) and runs it against the
# installed pong-server. Usage: run.sh SOURCE_DIR BUILD_DIR
set -euo pipefail
src="$1"
build="$2"
work="$(mktemp -d /tmp/pong-downstream.XXXXXX)"
server_pid=""
cleanup() {
  if [ -n "$server_pid" ]; then kill "$server_pid" 2>/dev/null || true; fi
  rm -rf "$work"
}
trap cleanup EXIT

prefix="$work/prefix"
cmake --install "$build" --prefix "$prefix" >"$work/install.log"

for header in pong/client/client.h pong/client/batch.h pong/client/context.h pong/client/observation.h \
  pong/client/action.h pong/client/frame_decoding.h pong/client/server_error.h \
  pong/client/stream_subscriber.h pong/client/request_channel.h pong/v1/pong.pb.h \
  pong/common/status.h pong/common/bit_frame.h pong/keys/curve_key.h; do
  [ -f "$prefix/include/$header" ] || { echo "not installed: include/$header"; exit 1; }
done
# Only the public headers: nothing of a part's src/, embedding/ or flags/ folders.
for internal in pong/client/connection.h client pong/client/zmq_context.h pong/client/curve_key_flags.h \
  common keys; do
  if [ -e "$prefix/include/$internal" ]; then
    echo "installed but internal (or outside pong/): include/$internal"
    exit 1
  fi
done
binaries=(pong-server bootstrap-agent pong-conformance pong-replay)
# pong-view where it is built (PONG_WITH_VIEWER=1, OpenCV found); never a stale one otherwise.
if [ "${PONG_WITH_VIEWER:-1}" = 1 ]; then
  binaries+=(pong-view)
elif [ -e "$prefix/bin/pong-view" ]; then
  echo "installed without OpenCV: bin/pong-view"
  exit 1
fi
for binary in "${binaries[@]}"; do
  [ -x "$prefix/bin/$binary" ] || { echo "not installed: bin/$binary"; exit 1; }
done
[ -f "$prefix/share/pong/proto/pong/v1/pong.proto" ] || { echo "pong.proto not installed"; exit 1; }
grep -q "ExecStart=$prefix/bin/pong-server " "$prefix/lib/systemd/system/pong-server.service" ||
  { echo "the systemd unit does not start the installed pong-server"; exit 1; }

# A project that knows nothing of this tree: only the install prefix.
cmake -S "$src/tests/downstream" -B "$work/build" -DCMAKE_PREFIX_PATH="$prefix" \
  -DCMAKE_BUILD_TYPE=Release >"$work/configure.log" || { cat "$work/configure.log"; exit 1; }
cmake --build "$work/build" >"$work/build.log" 2>&1 || { cat "$work/build.log"; exit 1; }

"$prefix/bin/pong-server" --bind 'tcp://127.0.0.1:*' --stream '' \
  --ready-file "$work/ready.json" --log-level warn &
server_pid=$!
for _ in $(seq 100); do
  [ -f "$work/ready.json" ] && break
  sleep 0.1
done
endpoint="$(sed -n 's/.*"endpoint":"\([^"]*\)".*/\1/p' "$work/ready.json")"
[ -n "$endpoint" ] || { echo "pong-server wrote no endpoint"; exit 1; }

output="$("$work/build/pong-downstream" "$endpoint")"
echo "$output"
[[ "$output" == *"300x200 frames"*"episode over: yes"* ]] ||
  { echo "unexpected output from pong-downstream"; exit 1; }
