#!/bin/sh
# pong-health-probe: the image's HEALTHCHECK, a pong.v1 handshake with the server in this
# container (version, encodings, limits; no world opened), failing after 2 s without a reply.
# With CURVE keys in PONG_KEYS (default /keys, the compose file's keys volume: server.pub and
# clients/probe.key, as pong-make-keys makes them) it connects with them; without, it connects
# plainly, as a server started without --curve-secret-key expects.
set -eu
keys="${PONG_KEYS:-/keys}"
set -- pong-conformance --server tcp://127.0.0.1:5555 --only handshake.version_1 --timeout-ms 2000
if [ -r "$keys/server.pub" ] && [ -r "$keys/clients/probe.key" ]; then
  set -- "$@" --server-public-key "$keys/server.pub" --client-secret-key "$keys/clients/probe.key"
fi
exec "$@"
