#!/usr/bin/env bash
# The container test: builds the images of docker/Dockerfile with podman and runs
# docker/compose.yaml with CURVE: the one-shot `keys` (a rerun keeps the keys), `server`
# until its HEALTHCHECK passes, fig5 with 4 trials of each agent and a pong-view spectator
# recording, then the swarm (three agents against the one server). It checks the keys' modes,
# the experiment's summary.json (4 trials of each agent, every learner above random), that the
# recording decodes as 300 x 200 frames, the swarm's CSVs, that the HEALTHCHECK passes on a
# plain (--insecure) server too, that the server in its container answers malformed requests
# with errors, and that clients without the right key are refused with the client's clear
# message within its timeout; and that Prometheus (localhost/pong-prometheus) takes the
# configuration and alert rules (promtool), saw the server's and the experiment's metrics move
# while fig5 ran and fires its authentication alert on the refused keys. Removes its
# containers, network and volumes; keeps the images (the base image, localhost/pong-server,
# localhost/pong-agent, localhost/pong-prometheus) for the next run.
# Needs root, podman, podman-compose, debootstrap and runc (scripts/install-deps.sh).
#
#   docker/test.sh BUILD_DIR   the images install the .debs CPack makes from BUILD_DIR (fast)
#   docker/test.sh             the images compile the project themselves (the Dockerfile's build stage)
#
# BASE_IMAGE (default localhost/bookworm-base) is the Debian 12 image the others start from;
# a localhost/ image that does not exist is made with debootstrap.
set -euo pipefail
root="$(cd "$(dirname "$0")/.." && pwd)"
build="${1:+$(cd "$1" && pwd)}"
project="p2p-test-$$"
base_image="${BASE_IMAGE:-localhost/bookworm-base}"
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
  podman rm --force --ignore "${project}_plain" "${project}_systemd" >/dev/null 2>&1 || true
  compose down --volumes >/dev/null 2>&1 || true
  podman network rm -f "${project}_default" >/dev/null 2>&1 || true
  rm -rf "$work"
}
trap cleanup EXIT
fail() {
  echo "FAIL: $*"
  for service in keys server prometheus fig5 spectator swarm-1; do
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
if ! podman image exists "$base_image"; then
  [[ "$base_image" == localhost/* ]] || { echo "no base image $base_image: pull it first"; exit 1; }
  step "base image $base_image (debootstrap --variant=minbase bookworm)"
  debootstrap --variant=minbase bookworm "$work/rootfs" http://deb.debian.org/debian \
    >"$work/debootstrap.log" 2>&1 || { tail -n 20 "$work/debootstrap.log"; exit 1; }
  tar -C "$work/rootfs" -c . | podman import - "$base_image" >"$work/import.log" 2>&1 ||
    { cat "$work/import.log"; exit 1; }
  rm -rf "$work/rootfs"
fi

build_args=(--isolation=chroot --format docker --build-arg "BASE_IMAGE=$base_image"
  --file "$root/docker/Dockerfile")
if [ -n "$build" ]; then
  step "Debian packages from $build (cpack)"
  cpack --config "$build/CPackConfig.cmake" -B "$work/cpack" >"$work/cpack.log" 2>&1 ||
    { cat "$work/cpack.log"; exit 1; }
  mkdir "$work/debs"
  cp "$work"/cpack/*.deb "$work/debs/"
  build_args+=(--build-context "debs=$work/debs")
fi
for target in agent server prometheus; do
  step "image localhost/pong-$target (podman build --target $target)"
  podman build "${build_args[@]}" --target "$target" --tag "localhost/pong-$target" "$root" \
    >"$work/build-$target.log" 2>&1 || { tail -n 30 "$work/build-$target.log"; exit 1; }
done
[ "$(podman image inspect --format '{{.Config.User}}' localhost/pong-server)" = pong ] ||
  fail "the server image does not run as the user pong"

# healthy CONTAINER: its HEALTHCHECK passes within 60 s.
healthy() {
  for _ in $(seq 60); do
    podman healthcheck run "$1" >/dev/null 2>&1 && return 0
    sleep 1
  done
  return 1
}
# finished CONTAINER SECONDS: it exits with status 0 within SECONDS.
finished() {
  local status
  status="$(timeout "$2" podman wait "$1")" || fail "$1 did not finish within $2 s"
  [ "$status" = 0 ] || fail "$1 exited with status $status"
}

step "promtool: the Prometheus configuration and its alert rules (check, and test on made-up series)"
podman run --rm --entrypoint sh --workdir /etc/prometheus localhost/pong-prometheus -c \
  "promtool check config prometheus.yml && promtool check rules alerts.yml &&
   promtool test rules alerts_test.yml" >"$work/promtool.log" 2>&1 ||
  { cat "$work/promtool.log"; fail "promtool refused the Prometheus configuration or its rules"; }
grep -c SUCCESS "$work/promtool.log" | xargs printf '%s promtool checks passed\n'

# prometheus CHECK: runs the Python statements CHECK, which may call query(PromQL) ->
# [(labels, value)], alerts() and rules() of Prometheus' HTTP API on the host's
# 127.0.0.1:9090, again every second for up to 60 s while an assertion fails (the first scrapes
# and evaluations take a few seconds).
prometheus() {
  python3 - "$1" <<'PY'
import json, sys, time, urllib.parse, urllib.request

def api(path, **params):
    url = "http://127.0.0.1:9090/api/v1/" + path + "?" + urllib.parse.urlencode(params)
    with urllib.request.urlopen(url, timeout=10) as response:
        body = json.load(response)
    assert body["status"] == "success", body
    return body["data"]

def query(promql):
    return [(r["metric"], float(r["value"][1])) for r in api("query", query=promql)["result"]]

def alerts():
    return api("alerts")["alerts"]

def rules():
    return [rule["name"] for group in api("rules")["groups"] for rule in group["rules"]]

deadline = time.monotonic() + 60
while True:
    try:
        exec(sys.argv[1])
        break
    except (AssertionError, OSError, KeyError, IndexError) as error:
        if time.monotonic() > deadline:
            print("Prometheus:", repr(error))
            sys.exit(1)
        time.sleep(1)
PY
}

step "the HEALTHCHECK of a plain server (the image's own command, --insecure)"
# (podman logs that it cannot reach systemd to run health checks on a timer: not needed here.)
podman run --detach --name "${project}_plain" localhost/pong-server >/dev/null 2>"$work/plain.log"
healthy "${project}_plain" || fail "the HEALTHCHECK of a plain server did not pass within 60 s"
podman rm -f "${project}_plain" >/dev/null 2>&1

step "compose: keys, the CURVE key pairs in the volume keys"
compose up --detach --no-deps keys >"$work/compose.log" 2>&1 || { cat "$work/compose.log"; exit 1; }
finished "${project}_keys_1" 60
keys="$(podman volume inspect --format '{{.Mountpoint}}' "${project}_keys")"
# owned PATH MODE: PATH has MODE and belongs to the image's user pong (uid 10001).
owned() {
  [ "$(stat -c '%a %u' "$1")" = "$2 10001" ] || fail "$(stat -c '%a %u' "$1") $1: not $2 and pong's"
}
owned "$keys" 700
owned "$keys/clients" 700
for prefix in server clients/agent clients/spectator clients/swarm clients/probe; do
  owned "$keys/$prefix.key" 600
  owned "$keys/$prefix.pub" 600
done
before="$(cd "$keys" && md5sum server.* clients/*)"
podman start --attach "${project}_keys_1" >"$work/keys-rerun.log" 2>&1 ||
  { cat "$work/keys-rerun.log"; fail "the rerun of keys failed"; }
[ "$(cd "$keys" && md5sum server.* clients/*)" = "$before" ] || fail "the rerun of keys changed them"
echo "5 key pairs, mode 600 in folders of mode 700, all the user pong's; a rerun kept them"

step "compose: the server with CURVE, until its HEALTHCHECK (a handshake with the probe's key) passes"
compose up --detach --no-deps server >>"$work/compose.log" 2>&1 || { cat "$work/compose.log"; exit 1; }
healthy "${project}_server_1" || fail "the server's HEALTHCHECK did not pass within 60 s"

step "compose: Prometheus, scraping the server and fig5"
compose up --detach --no-deps prometheus >>"$work/compose.log" 2>&1 ||
  { cat "$work/compose.log"; exit 1; }

# The spectator first: it waits for the experiment's first world. podman-compose starts the
# services of one call in its own order (fig5 first), and reruns each one's dependencies.
step "compose: the spectator, then fig5 --trials 4"
compose up --detach --no-deps spectator >>"$work/compose.log" 2>&1 ||
  { cat "$work/compose.log"; exit 1; }
compose up --detach --no-deps fig5 >>"$work/compose.log" 2>&1 || { cat "$work/compose.log"; exit 1; }
finished "${project}_fig5_1" 300
finished "${project}_spectator_1" 60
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

# The spectator joins a world wherever its trial is, and a batched trial of fig5 --trials 4
# lives about 2 s: a few frames (as few as 4 seen) before the world closes are a recording.
frames = sorted((data / "spectator").glob("*.png"))
assert len(frames) >= 1, "the spectator recorded no frame"
for frame in frames:
    width, height, rows = decode(frame)
    assert (width, height) == (300, 200), f"{frame.name} is {width} x {height}"
    assert len(set(rows)) > 1, f"{frame.name} is blank"
print(f"spectator: {len(frames)} frames of 300 x 200 decoded")
EOF

step "Prometheus: the server's and the experiment's metrics moved while fig5 ran"
# A counter moved: two of its samples differ (the agent serves its metrics only while it runs).
prometheus '
moved = {}
for metric, job in [("pong_world_steps_total", "pong-server"),
                    ("pong_server_requests_handled_total", "pong-server"),
                    ("pong_experiment_steps_total", "bootstrap-agent")]:
    window = "%s{job=\"%s\"}[30m]" % (metric, job)
    changes = query("sum(max_over_time(%s) - min_over_time(%s))" % (window, window))
    assert changes and changes[0][1] > 0, "%s of %s did not move: %s" % (metric, job, changes)
    moved[metric] = changes[0][1]
assert query("up{job=\"pong-server\"}")[0][1] == 1, "the server is not up"
missing = {"PongServerDown", "PongAuthenticationFailures", "PongReplyQueueFull",
           "PongQuotaRefusals"} - set(rules())
assert not missing, "rules not loaded: %s" % missing
print("moved while fig5 ran:", ", ".join("%s +%d" % m for m in moved.items()))
' || fail "Prometheus did not see the metrics move"

# podman-compose creates the three containers and three podman starts start them at once (one
# `up` would start them one after the other, seconds apart, and a run takes seconds).
step "compose: the swarm, three agents against the one server"
compose up --no-start swarm-1 swarm-2 swarm-3 >>"$work/compose.log" 2>&1 ||
  { cat "$work/compose.log"; exit 1; }
swarm=("${project}_swarm-1_1" "${project}_swarm-2_1" "${project}_swarm-3_1")
for agent in "${swarm[@]}"; do
  podman start "$agent" >/dev/null &
done
wait
for agent in "${swarm[@]}"; do
  finished "$agent" 300
done
# Whether their runs overlapped depends on the machine's load: told, not checked.
podman inspect --format '{{.State.StartedAt.UnixNano}} {{.State.FinishedAt.UnixNano}}' "${swarm[@]}" |
  awk 'NR == 1 { first = $1; printf "swarm: each run, its start after the first one and its length:" }
       { printf " %+.1f s, %.1f s;", ($1 - first) / 1e9, ($2 - $1) / 1e9 } END { print "" }'
python3 - "$data" <<'EOF' || fail "the swarm's output is wrong"
import csv, pathlib, sys

data = pathlib.Path(sys.argv[1])
hits = {}
for seed in (1, 2, 3):
    with open(data / f"swarm-seed-{seed}.csv", newline="") as f:
        rows = list(csv.DictReader(f))
    assert len(rows) == 10, f"seed {seed}: {len(rows)} episodes, not 10"
    hits[seed] = [int(row["hits"]) for row in rows]
assert len({tuple(h) for h in hits.values()}) == 3, f"two seeds gave the same episodes: {hits}"
print("swarm: 3 agents, 10 episodes each; hits per seed:", {s: sum(h) for s, h in hits.items()})
EOF

network="${project}_default"
# client NAME COMMAND: runs the shell command COMMAND in the agent image on the compose network,
# with the volume keys at /keys; its output goes to $work/NAME.log.
client() {
  podman run --rm --network "$network" --volume "${project}_keys:/keys:ro" --entrypoint sh \
    localhost/pong-agent -c "$2" >"$work/$1.log" 2>&1
}

step "bad input in the container: malformed, unknown and oversized requests"
client errors "pong-conformance --server tcp://server:5555 --only errors \
  --server-public-key /keys/server.pub --client-secret-key /keys/clients/probe.key" ||
  { cat "$work/errors.log"; fail "the server in its container mishandles bad input"; }
tail -n 1 "$work/errors.log"

# refused NAME TEXT KEY_FLAGS: a one-episode agent run with KEY_FLAGS (/tmp/mallory.key and
# .pub are a pair the server does not know) must fail with TEXT and the endpoint within the
# client's timeout of 5 s (6 s with the agent's start), not hang.
refused() {
  local status waited
  set +e
  client "$1" "pong-keygen /tmp/mallory >/dev/null && begin=\$(date +%s%N) &&
    bootstrap-agent train --server tcp://server:5555 --episodes 1 $3;
    status=\$?; echo waited \$(((\$(date +%s%N) - begin) / 1000000)) ms; exit \$status"
  status=$?
  set -e
  [ "$status" -ne 0 ] || fail "$1: the agent ran (status 0)"
  grep -q "$2 tcp://server:5555" "$work/$1.log" ||
    { cat "$work/$1.log"; fail "$1: no '$2 tcp://server:5555' message"; }
  waited="$(sed -n 's/^waited \([0-9]*\) ms$/\1/p' "$work/$1.log")"
  if [ -z "$waited" ] || [ "$waited" -gt 6000 ]; then
    cat "$work/$1.log"
    fail "$1: refused after ${waited:-?} ms, not within the 5 s timeout"
  fi
  echo "$1: refused after $waited ms: $(grep -o "$2 tcp://server:5555" "$work/$1.log" | head -n 1)"
}

step "clients without the right key: refused with the client's message within its timeout"
refused unknown-client-key "authentication failed or server unreachable at" \
  "--server-public-key /keys/server.pub --client-secret-key /tmp/mallory.key"
refused wrong-server-key "authentication failed or server unreachable at" \
  "--server-public-key /tmp/mallory.pub --client-secret-key /keys/clients/agent.key"
refused plain-client "server unavailable at" ""
# (The log is read whole into a file first: under pipefail, grep -q's early exit would kill
# podman logs with SIGPIPE and fail the check on a log that holds the line.)
podman logs "${project}_server_1" >"$work/server.log" 2>&1
grep -q "is not in --authorized-keys" "$work/server.log" ||
  fail "the server did not log its refusal of the unknown client key"

step "Prometheus: the refused keys fire PongAuthenticationFailures"
prometheus '
firing = [a for a in alerts() if a["labels"]["alertname"] == "PongAuthenticationFailures"
          and a["state"] == "firing"]
assert firing, "not firing: %s" % alerts()
failures = query("sum by (reason) (pong_server_handshake_failures_total{job=\"pong-server\"})")
print("PongAuthenticationFailures firing; handshake failures by reason:",
      {labels["reason"]: int(value) for labels, value in failures if value > 0})
' || fail "Prometheus did not alert on the refused keys"

step "the systemd unit: pong-server.service started by systemd as PID 1 in a container"
# The image: the base, systemd and the server package's dependencies (a layer kept while they
# stay the same), then the server's binary and unit as its package installed them.
mkdir "$work/systemd"
depends="$(podman run --rm --entrypoint dpkg-query localhost/pong-server -W -f '${Depends}' pong-server \
  2>"$work/depends.log" | sed 's/ ([^)]*)//g; s/ |[^,]*//g; s/,/ /g')"
[ -n "$depends" ] || { cat "$work/depends.log"; fail "no dependencies of pong-server in its image"; }
cat >"$work/systemd/Containerfile" <<EOF
FROM $base_image
RUN apt-get update -qq \\
 && DEBIAN_FRONTEND=noninteractive apt-get install -y -qq --no-install-recommends \\
      systemd $depends >/dev/null \\
 && rm -rf /var/lib/apt/lists/*
COPY --from=localhost/pong-server /usr/bin/pong-server /usr/bin/pong-server
COPY --from=localhost/pong-server /usr/lib/systemd/system/pong-server.service /usr/lib/systemd/system/
CMD ["/lib/systemd/systemd"]
EOF
podman build --isolation=chroot --format docker --tag localhost/pong-systemd-test "$work/systemd" \
  >"$work/build-systemd.log" 2>&1 || { tail -n 30 "$work/build-systemd.log"; exit 1; }
# --privileged: the unit's sandbox (ProtectSystem, PrivateTmp, ...) is made of mount namespaces,
# which systemd cannot create in an unprivileged container (the unit fails with 226/NAMESPACE).
podman run --detach --name "${project}_systemd" --privileged --systemd=always \
  localhost/pong-systemd-test >/dev/null
in_systemd() { podman exec "${project}_systemd" "$@"; }
# Booted: "running", or "degraded" if a unit this container cannot run failed; systemctl
# cannot connect before systemd has made its bus.
state=""
for _ in $(seq 60); do
  state="$(in_systemd systemctl is-system-running 2>/dev/null)" || true
  [ "$state" = running ] || [ "$state" = degraded ] && break
  sleep 1
done
[ "$state" = running ] || [ "$state" = degraded ] || fail "systemd in its container is '$state'"
in_systemd systemctl start pong-server
served=0
for _ in $(seq 20); do
  if podman run --rm --network "container:${project}_systemd" --entrypoint pong-conformance \
    localhost/pong-agent --server tcp://127.0.0.1:5555 --stream tcp://127.0.0.1:5556 \
    >"$work/systemd-conformance.log" 2>&1; then
    served=1
    break
  fi
  sleep 1
done
[ "$served" = 1 ] || {
  in_systemd journalctl --unit pong-server --no-pager | tail -n 20
  cat "$work/systemd-conformance.log"
  fail "the unit's server did not pass pong-conformance"
}
echo "pong-conformance against the unit's server: $(tail -n 1 "$work/systemd-conformance.log")"
pid="$(in_systemd systemctl show --property MainPID --value pong-server)"
uid="$(in_systemd stat -c %u "/proc/$pid")"
[ "$uid" -ne 0 ] || fail "the unit's server runs as root, not as a dynamic user"
[ "$(in_systemd systemctl show --property NRestarts --value pong-server)" = 0 ] ||
  fail "the unit's server restarted"
in_systemd systemctl stop pong-server
result="$(in_systemd systemctl show --property Result --value pong-server)"
status="$(in_systemd systemctl show --property ExecMainStatus --value pong-server)"
if [ "$result" != success ] || [ "$status" != 0 ]; then
  fail "the unit's server did not stop cleanly: result $result, exit status $status"
fi
echo "the unit ran the server as the dynamic user $uid, served, and stopped cleanly on SIGTERM"
podman rm -f "${project}_systemd" >/dev/null

step "done: the keys, the images, the compose runs, their outputs and the systemd unit are right"
