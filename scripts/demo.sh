#!/usr/bin/env bash
# Fresh Debian 12 machine -> packages, build, then the main job: a pong-server and a
# bootstrapping agent that connects to it over TCP and learns from pixels. It installs and
# builds only what the main job needs (scripts/test.sh installs and builds the rest).
set -euo pipefail
cd "$(dirname "$0")/.."
echo "== Installing the Debian packages of the main job (scripts/install-deps.sh --main) =="
scripts/install-deps.sh --main
echo "== Building pong-server and bootstrap-agent (UNITY_BUILD=1 scripts/build.sh pong-server bootstrap-agent) =="
UNITY_BUILD=1 scripts/build.sh pong-server bootstrap-agent
echo
PORT="${PONG_PORT:-5555}"
build/server/pong-server --bind "tcp://127.0.0.1:${PORT}" --stream "tcp://127.0.0.1:$((PORT + 1))" \
  --log-level warn &
SERVER_PID=$!
trap 'kill "$SERVER_PID" 2>/dev/null || true; wait "$SERVER_PID" 2>/dev/null || true' EXIT
AGENT=build/agent/cli/bootstrap-agent
SERVER="tcp://127.0.0.1:${PORT}"
rm -rf out/demo && mkdir -p out/demo
echo "== What the agent perceives, from pixels alone (paper Table I) =="
"$AGENT" perceive --server "$SERVER" --episodes 3
echo
echo "== Learning from pixels: Fig. 5 in small (10 trials x 30 episodes of random, full, loi, loo) =="
echo "   (a hit is +1; an episode capped at 1000 steps holds about 11 hits)"
"$AGENT" experiment fig5 --server "$SERVER" --trials 10 --jobs 4 --out out/demo/fig5 "$@"
echo
echo "Learning curves with 95% confidence bands: out/demo/fig5/fig5.png; per-episode rows:"
echo "out/demo/fig5/trials.csv. One agent at a time: $AGENT train --agent loi --episodes 30"
