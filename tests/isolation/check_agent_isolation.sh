#!/usr/bin/env bash
# What the agent's libraries may reach, checked on their archives and sources.
#
# Usage:
#   check_agent_isolation.sh world SOURCE_DIR ARCHIVE...
#     The agent learns from pixels: fails when an agent library references a pong::world or
#     pong::server symbol, or an agent source includes a server header or asks for ground truth.
#   check_agent_isolation.sh pure SOURCE_DIR LIBRARY_DIR ARCHIVE [EXECUTABLE]
#     A library that needs only the agent core and common (perception and learning see a world
#     only through agent/core's port; the analysis knows episode records, not how they were
#     produced): fails when ARCHIVE references a ZeroMQ, protobuf (or generated pong.v1),
#     client or OpenCV symbol, when EXECUTABLE (linked with that library alone) needs libzmq,
#     libprotobuf or OpenCV, or when a source under LIBRARY_DIR (e.g. agent/learning) includes
#     a header outside LIBRARY_DIR, agent/core and common (a client, server, proto, runtime or
#     other agent library header) or a ZeroMQ, protobuf or OpenCV one. agent/core itself is
#     held to agent/core and common.
# Prints one line per check and 'N passed, N failed'; exits 1 when a check failed.
set -euo pipefail
mode="$1"
src="$2"
shift 2
passed=0
failed=0
pass() {
  echo "ok: $1"
  passed=$((passed + 1))
}
fail() {
  echo "FAIL: $1"
  failed=$((failed + 1))
}
hits=$(mktemp)
trap 'rm -f "$hits"' EXIT

# Quoted includes of the files under $1 (a folder) whose path does not start with one of
# the allowed prefixes that follow.
includes_outside() {
  local dir="$1"
  shift
  local allowed
  allowed=$(printf '%s|' "$@")
  grep -rnE '^[[:space:]]*#[[:space:]]*include[[:space:]]*"' "$dir" |
    grep -vE "#[[:space:]]*include[[:space:]]*\"(${allowed%|})" || true
}

case "$mode" in
  world)
    for archive in "$@"; do
      if nm -C --undefined-only "$archive" | grep -E "pong::(world|server)::" >"$hits"; then
        fail "$(basename "$archive") references the world/server:"
        head -5 "$hits"
      else
        pass "$(basename "$archive") references no pong::world or pong::server symbol"
      fi
    done
    agent_dirs=("$src/agent/core" "$src/agent/perception" "$src/agent/learning"
      "$src/agent/runtime" "$src/agent/analysis" "$src/agent/experiment")
    if grep -rnE '#include "server/' "${agent_dirs[@]}"; then
      fail "an agent library includes a server header"
    else
      pass "no agent library includes a server header"
    fi
    # The one exception, on purpose: experiment iteration's upper reference arm (`truth`)
    # learns over the true surface variables, and only through this file.
    truth_reference="$src/agent/experiment/ground_truth_perceiver"
    if grep -rn "GroundTruth" "${agent_dirs[@]}" "$src/agent/cli" |
      grep -v "^$truth_reference\.\(h\|cc\):"; then
      fail "agent code mentions ground truth (outside $truth_reference.h/.cc)"
    else
      pass "no agent code asks for ground truth (but the truth reference arm's perceiver)"
    fi
    ;;
  pure)
    lib="$1"
    archive="$2"
    executable="${3:-}"
    # Defined symbols count too: inline functions of a header (cppzmq, cv::Mat) are emitted
    # into the archive as weak definitions.
    transport='zmq_[a-z]|zmq::|google::protobuf::|pong::v1::|pong::client::|(^|[^[:alnum:]_])cv::'
    if nm -C "$archive" | grep -E "$transport" >"$hits"; then
      fail "$(basename "$archive") references ZeroMQ, protobuf, the client or OpenCV:"
      head -5 "$hits"
    else
      pass "$(basename "$archive") references no ZeroMQ, protobuf or OpenCV symbol"
    fi
    if [ -n "$executable" ]; then
      if readelf -d "$executable" | grep -E 'NEEDED.*(libzmq|libprotobuf|libopencv)' >"$hits"; then
        fail "$(basename "$executable"), linked with $lib alone, needs:"
        cat "$hits"
      else
        pass "$(basename "$executable") needs neither libzmq, libprotobuf nor OpenCV"
      fi
    fi
    includes_outside "$src/$lib" "$lib/" agent/core/ pong/common/ >"$hits"
    if [ -s "$hits" ]; then
      fail "$lib includes headers outside $lib, agent/core and common:"
      cat "$hits"
    else
      pass "$lib includes only $lib, agent/core and common headers"
    fi
    includes_outside "$src/agent/core" agent/core/ pong/common/ >"$hits"
    if [ -s "$hits" ]; then
      fail "agent/core includes headers outside agent/core and common:"
      cat "$hits"
    else
      pass "agent/core includes only agent/core and common headers"
    fi
    if grep -rnE '#[[:space:]]*include[[:space:]]*<(zmq|google/protobuf|opencv)' \
      "$src/$lib" "$src/agent/core" >"$hits"; then
      fail "$lib or agent/core includes a ZeroMQ, protobuf or OpenCV header:"
      cat "$hits"
    else
      pass "$lib and agent/core include no ZeroMQ, protobuf or OpenCV header"
    fi
    ;;
  *)
    echo "unknown mode '$mode': world or pure" >&2
    exit 2
    ;;
esac
echo "$passed passed, $failed failed"
[ "$failed" -eq 0 ]
