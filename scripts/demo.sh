#!/usr/bin/env bash
# Fresh Debian 12 machine -> packages, build, then the main job: a pong-server and a
# bootstrapping agent that connects to it over TCP and learns from pixels.
set -euo pipefail
cd "$(dirname "$0")/.."
scripts/install-deps.sh
scripts/build.sh
PORT="${PONG_PORT:-5555}"
build/server/pong-server --bind "tcp://127.0.0.1:${PORT}" --stream "tcp://127.0.0.1:$((PORT + 1))" &
SERVER_PID=$!
trap 'kill "$SERVER_PID" 2>/dev/null || true; wait "$SERVER_PID" 2>/dev/null || true' EXIT
AGENT=build/agent/cli/bootstrap-agent
SERVER="tcp://127.0.0.1:${PORT}"
mkdir -p out/demo
echo "== What the agent perceives, from pixels alone (paper Table I) =="
"$AGENT" perceive --server "$SERVER" --episodes 3
echo
echo "== Learning: Sarsa(lambda) with leave-one-in refinement, 30 episodes (hits 11 = the 1000-step cap) =="
"$AGENT" train --server "$SERVER" --agent loi --episodes 30 --csv out/demo/train.csv "$@"
echo
echo "Per-episode results: out/demo/train.csv"
