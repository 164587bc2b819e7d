#!/usr/bin/env bash
# The container test: builds the images of docker/Dockerfile with podman, runs docker/compose.yaml
# (pong-server, fig5 with 4 trials of each agent, a pong-view spectator recording) and checks
# the experiment's summary.json (4 trials of each agent, every learner above random), that the
# recording decodes as 300 x 200 frames, that the server in its container answers malformed
# requests with errors, and that an agent that cannot reach the server fails with the client's
# "server unavailable at ..." message. Removes its containers, network and volume; keeps the
# images (localhost/bookworm-base, localhost/pong-server, localhost/pong-agent) for the next run.
# Needs root, podman, podman-compose, debootstrap and runc (scripts/install-deps.sh).
#
#   docker/test.sh BUILD_DIR   the images install the .debs CPack makes from BUILD_DIR (fast)
#   docker/test.sh             the images compile the project themselves (the Dockerfile's build stage)
set -euo pipefail
root="$(cd "$(dirname "$0")/.." && pwd)"
build="${1:+$(cd "$1" && pwd)}"
project="p2p-test-$$"
start=$SECONDS

work="$(mktemp -d /tmp/p2p-docker.XXXXXX)"
# The engine settings these machines need: runc (crun fails on their cgroups), no ulimits.
cat >"$work/containers.conf" <<'EOF'
[containers]
default_ulimits = []
[engine]
runtime = "runc"
EOF
export CONTAINERS_CONF="$work/containers.conf"

compose() { podman-compose --project-name "$project" --file "$root/docker/compose.yaml" "$@"; }
cleanup() {
  compose down --volumes >/dev/null 2>&1 || true
  podman network rm -f "${project}_default" >/dev/null 2>&1 || true
  rm -rf "$work"
}
trap cleanup EXIT
fail() {
  echo "FAIL: $*"
  for service in server fig5 spectator; do
    echo "---- logs of $service"
    podman logs --tail 20 "${project}_${service}_1" 2>&1 || true
  done
  exit 1
}
# step NAME: prints the time so far and what comes next.
step() { printf '== [%3ds] %s\n' $((SECONDS - start)) "$*"; }

[ "$(id -u)" -eq 0 ] || { echo "docker/test.sh runs debootstrap and podman as root: run it as root"; exit 1; }
for tool in podman podman-compose debootstrap runc python3; do
  command -v "$tool" >/dev/null ||
    { echo "no $tool: install podman podman-compose debootstrap runc (scripts/install-deps.sh)"; exit 1; }
done

# The base image: no registry here, so a minimal Debian 12 made with debootstrap, once.
if ! podman image exists localhost/bookworm-base; then
  step "base image localhost/bookworm-base (debootstrap --variant=minbase bookworm)"
  debootstrap --variant=minbase bookworm "$work/rootfs" http://deb.debian.org/debian \
    >"$work/debootstrap.log" 2>&1 || { tail -n 20 "$work/debootstrap.log"; exit 1; }
  tar -C "$work/rootfs" -c . | podman import - localhost/bookworm-base >/dev/null
  rm -rf "$work/rootfs"
fi

build_args=(--isolation=chroot --format docker --build-arg BASE_IMAGE=localhost/bookworm-base
  --file "$root/docker/Dockerfile")
if [ -n "$build" ]; then
  step "Debian packages from $build (cpack)"
  cpack --config "$build/CPackConfig.cmake" -B "$work/cpack" >"$work/cpack.log" 2>&1 ||
    { cat "$work/cpack.log"; exit 1; }
  mkdir "$work/debs"
  cp "$work"/cpack/*.deb "$work/debs/"
  build_args+=(--build-context "debs=$work/debs")
fi
for target in agent server; do
  step "image localhost/pong-$target (podman build --target $target)"
  podman build "${build_args[@]}" --target "$target" --tag "localhost/pong-$target" "$root" \
    >"$work/build-$target.log" 2>&1 || { tail -n 30 "$work/build-$target.log"; exit 1; }
done
[ "$(podman image inspect --format '{{.Config.User}}' localhost/pong-server)" = pong ] ||
  fail "the server image does not run as the user pong"

step "compose: the server, until its HEALTHCHECK (a handshake) passes"
compose up --detach server >"$work/compose.log" 2>&1 || { cat "$work/compose.log"; exit 1; }
healthy=0
for _ in $(seq 60); do
  if podman healthcheck run "${project}_server_1" >/dev/null 2>&1; then
    healthy=1
    break
  fi
  sleep 1
done
[ "$healthy" = 1 ] || fail "the server's HEALTHCHECK did not pass within 60 s"

step "compose: fig5 --trials 4 and the spectator"
compose up --detach --no-deps fig5 spectator >>"$work/compose.log" 2>&1 ||
  { cat "$work/compose.log"; exit 1; }
agent_status="$(timeout 300 podman wait "${project}_fig5_1")" || fail "fig5 did not finish within 300 s"
[ "$agent_status" = 0 ] || fail "fig5 exited with status $agent_status"
spectator_status="$(timeout 60 podman wait "${project}_spectator_1")" ||
  fail "the spectator did not finish within 60 s of the experiment"
[ "$spectator_status" = 0 ] || fail "the spectator exited with status $spectator_status"
step "experiment and recording done"

data="$(podman volume inspect --format '{{.Mountpoint}}' "${project}_results")"
python3 - "$data" <<'EOF' || fail "the experiment's or the spectator's output is wrong"
import json, pathlib, struct, sys, zlib

data = pathlib.Path(sys.argv[1])
summary = json.loads((data / "fig5" / "summary.json").read_text())
agents = summary["agents"]
assert summary["agent_order"] == ["random", "full", "loi", "loo"], summary["agent_order"]
for name in summary["agent_order"]:
    assert agents[name]["trials"] == 4, f"{name}: {agents[name]['trials']} trials, not 4"
random_high = agents["random"]["ci95_all_episodes"][1]
for name in ("full", "loi", "loo"):
    mean = agents[name]["mean_hits_all_episodes"]
    assert mean > random_high, f"{name}: mean hits {mean:.2f} not above random's {random_high:.2f}"
    print(f"{name}: {mean:.2f} hits per episode (random: at most {random_high:.2f})")
png = data / "fig5" / "fig5.png"
assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n", "fig5.png is not a PNG"

def decode(path):
    """The pixels of a grayscale 8-bit PNG (filter bytes removed), checking every chunk's CRC."""
    raw = path.read_bytes()
    assert raw[:8] == b"\x89PNG\r\n\x1a\n", f"{path.name}: no PNG signature"
    pos, idat, header = 8, b"", None
    while pos < len(raw):
        length, kind = struct.unpack(">I4s", raw[pos:pos + 8])
        body = raw[pos + 8:pos + 8 + length]
        (crc,) = struct.unpack(">I", raw[pos + 8 + length:pos + 12 + length])
        assert zlib.crc32(kind + body) == crc, f"{path.name}: bad CRC in {kind}"
        if kind == b"IHDR":
            header = struct.unpack(">IIBBBBB", body)
        elif kind == b"IDAT":
            idat += body
        pos += 12 + length
    width, height, depth, color = header[:4]
    channels = {0: 1, 2: 3, 4: 2, 6: 4}[color]
    rows = zlib.decompress(idat)
    assert len(rows) == height * (1 + width * channels * depth // 8), f"{path.name}: short image"
    return width, height, rows

frames = sorted((data / "spectator").glob("*.png"))
assert len(frames) >= 10, f"the spectator recorded {len(frames)} frames"
for frame in frames:
    width, height, rows = decode(frame)
    assert (width, height) == (300, 200), f"{frame.name} is {width} x {height}"
    assert len(set(rows)) > 1, f"{frame.name} is blank"
print(f"spectator: {len(frames)} frames of 300 x 200 decoded")
EOF

step "bad input in the container: malformed, unknown and oversized requests"
network="${project}_default"
podman run --rm --network "$network" --entrypoint pong-conformance localhost/pong-agent \
  --server tcp://server:5555 --only errors >"$work/errors.log" 2>&1 ||
  { cat "$work/errors.log"; fail "the server in its container mishandles bad input"; }
tail -n 1 "$work/errors.log"

step "an agent that cannot reach the server"
podman stop --time 5 "${project}_server_1" >/dev/null 2>&1
set +e
timeout 60 podman run --rm --network "$network" localhost/pong-agent \
  train --server tcp://server:5555 --episodes 1 >"$work/unreachable.log" 2>&1
status=$?
set -e
[ "$status" -ne 0 ] && [ "$status" -ne 124 ] || fail "an unreachable server gave status $status (124: a hang)"
grep -q "server unavailable at tcp://server:5555" "$work/unreachable.log" ||
  { cat "$work/unreachable.log"; fail "no 'server unavailable at tcp://server:5555' message"; }
grep -m1 "server unavailable" "$work/unreachable.log"

step "done: the images, the compose run and its outputs are right"
