#!/usr/bin/env bash
# The agent learns from pixels: its libraries must not reach the world or ground truth.
# Usage: check_agent_isolation.sh SOURCE_DIR ARCHIVE...
# Fails (exit 1) naming the offence when an agent library references a pong::world or
# pong::server symbol, or an agent source includes a server header or asks for ground truth.
set -euo pipefail
src="$1"
shift
status=0
for archive in "$@"; do
  if nm -C --undefined-only "$archive" | grep -E "pong::(world|server)::" >/tmp/isolation.$$; then
    echo "FAIL: $(basename "$archive") references the world/server:"
    head -5 /tmp/isolation.$$
    status=1
  else
    echo "ok: $(basename "$archive") references no pong::world or pong::server symbol"
  fi
done
rm -f /tmp/isolation.$$
agent_dirs=("$src/agent/core" "$src/agent/perception" "$src/agent/learning" "$src/agent/runtime" "$src/agent/experiment")
if grep -rnE '#include "server/' "${agent_dirs[@]}"; then
  echo "FAIL: an agent library includes a server header"
  status=1
else
  echo "ok: no agent library includes a server header"
fi
if grep -rn "GroundTruth" "${agent_dirs[@]}" "$src/agent/cli"; then
  echo "FAIL: agent code mentions ground truth"
  status=1
else
  echo "ok: no agent code asks for ground truth"
fi
if [ "$status" -eq 0 ]; then echo "$(( $# + 2 )) passed, 0 failed"; fi
exit "$status"
