#!/usr/bin/env bash
# The debian_packages test: makes the Debian packages with CPack from a built tree and checks
# what each holds and depends on, that the systemd unit is sandboxed and loads, and that apt
# can install all four on this machine. Usage: test.sh BUILD_DIR
set -euo pipefail
build="$1"
work="$(mktemp -d /tmp/pong-debs.XXXXXX)"
trap 'rm -rf "$work"' EXIT
failures=0
fail() {
  echo "FAIL: $*"
  failures=$((failures + 1))
}

cpack --config "$build/CPackConfig.cmake" -B "$work" >"$work/cpack.log" 2>&1 ||
  { cat "$work/cpack.log"; exit 1; }
version="$(sed -n 's/^set(CPACK_PACKAGE_VERSION "\(.*\)")$/\1/p' "$build/CPackConfig.cmake")"
arch="$(dpkg --print-architecture)"
deb() { echo "$work/$1_${version}_${arch}.deb"; }

# field PACKAGE FIELD: one control field of a package.
field() { dpkg-deb -f "$(deb "$1")" "$2"; }
# expect_files PACKAGE PATH...: the package holds each path.
expect_files() {
  local package="$1" contents
  shift
  contents="$(dpkg-deb -c "$(deb "$package")" | awk '{print $6}')"
  for path in "$@"; do
    grep -qx "./$path" <<<"$contents" || fail "$package does not hold /$path"
  done
}
# reject_files PACKAGE PATTERN: no path of the package matches.
# (The listing is read whole first: under pipefail, grep -q's early exit would fail dpkg-deb.)
reject_files() {
  local contents
  contents="$(dpkg-deb -c "$(deb "$1")" | awk '{print $6}')"
  if grep -qE "$2" <<<"$contents"; then
    fail "$1 holds a path matching $2"
  fi
}
# expect_depends PACKAGE NAME...: each name is among the package's dependencies.
expect_depends() {
  local package="$1" depends
  shift
  depends="$(field "$package" Depends)"
  for name in "$@"; do
    grep -qE "(^|, )$name( |,|$)" <<<"$depends" || fail "$package does not depend on $name: $depends"
  done
}

for package in pong-server bootstrap-agent libpong-client-dev python3-pong-client; do
  [ -f "$(deb "$package")" ] || { echo "FAIL: no package $(basename "$(deb "$package")")"; exit 1; }
  echo "$package: $(field "$package" Depends)"
done

expect_files pong-server usr/bin/pong-server usr/lib/systemd/system/pong-server.service
reject_files pong-server 'bootstrap-agent|pong-view|include/'
expect_depends pong-server libc6 libstdc\\+\\+6 libzmq5 'libprotobuf[0-9]+' 'libspdlog[0-9.]+-fmt[0-9]+'

expect_files bootstrap-agent usr/bin/bootstrap-agent usr/bin/pong-conformance usr/bin/pong-replay \
  usr/bin/pong-record usr/bin/pong-dataset
reject_files bootstrap-agent 'pong-server|include/|dist-packages'
expect_depends bootstrap-agent libzmq5 'libprotobuf[0-9]+' 'libhdf5-[0-9a-z.-]+'
# pong-view, the one binary that needs OpenCV, where the build has it (PONG_WITH_VIEWER=1).
if [ "${PONG_WITH_VIEWER:-1}" = 1 ]; then
  expect_files bootstrap-agent usr/bin/pong-view
  expect_depends bootstrap-agent 'libopencv-core[0-9]+' 'libopencv-videoio[0-9]+' \
    'libopencv-highgui[0-9]+'
else
  reject_files bootstrap-agent 'pong-view'
  if grep -q libopencv <<<"$(field bootstrap-agent Depends)"; then
    fail "bootstrap-agent depends on OpenCV without pong-view"
  fi
fi
[ "$(field bootstrap-agent Recommends)" = gnuplot-nox ] || fail "bootstrap-agent does not recommend gnuplot-nox"

expect_files libpong-client-dev usr/include/pong/client/client.h usr/include/pong/client/observation.h \
  usr/include/pong/client/request_channel.h usr/include/pong/v1/pong.pb.h \
  usr/lib/libpong_client.a usr/lib/libpong_protocol.a usr/lib/cmake/Pong/PongConfig.cmake \
  usr/lib/cmake/Pong/PongTargets.cmake usr/share/pong/proto/pong/v1/pong.proto
reject_files libpong-client-dev 'connection\.h|usr/bin/'
expect_depends libpong-client-dev libprotobuf-dev libzmq3-dev cppzmq-dev libfmt-dev pkg-config

# The Python client, its datasets module and the generated messages, where python3 finds them.
py=usr/lib/python3/dist-packages
expect_files python3-pong-client "$py/pong_client/__init__.py" "$py/pong_client/datasets.py" \
  "$py/pong_client/env.py" "$py/pong_client/vector_env.py" "$py/pong_client/libpong_client_native.so" \
  "$py/pong/v1/pong_pb2.py"
reject_files python3-pong-client 'usr/bin/|include/|__pycache__'
expect_depends python3-pong-client python3 python3-zmq python3-protobuf python3-numpy
[ "$(field python3-pong-client Recommends)" = python3-h5py ] ||
  fail "python3-pong-client does not recommend python3-h5py"
# The installed package imports on Debian's python3 from the unpacked tree alone.
pyroot="$work/pyroot"
dpkg-deb -x "$(deb python3-pong-client)" "$pyroot"
PYTHONPATH="$pyroot/$py" PYTHONDONTWRITEBYTECODE=1 /usr/bin/python3 -c \
  'import pong_client, pong_client.datasets as d; assert d.MINARI_VERSION' ||
  fail "the installed pong_client.datasets does not import"

# The unit as installed: loopback only, sandboxed, and valid for systemd with its binary.
root="$work/root"
dpkg-deb -x "$(deb pong-server)" "$root"
unit="$root/usr/lib/systemd/system/pong-server.service"
grep -q '^ExecStart=/usr/bin/pong-server --bind tcp://127.0.0.1:' "$unit" ||
  fail "the unit does not start /usr/bin/pong-server on loopback"
for setting in DynamicUser=yes ProtectSystem=strict ProtectHome=yes NoNewPrivileges=yes \
  PrivateTmp=yes 'RestrictAddressFamilies=AF_INET AF_INET6 AF_UNIX AF_NETLINK' CapabilityBoundingSet=; do
  grep -qx "$setting" "$unit" || fail "the unit lacks $setting"
done
sed "s|/usr/bin/pong-server|$root/usr/bin/pong-server|" "$unit" >"$work/pong-server.service"
systemd-analyze verify "$work/pong-server.service" || fail "systemd-analyze verify rejects the unit"
exposure="$(systemd-analyze security --offline=yes "$work/pong-server.service" 2>/dev/null |
  sed -n 's/.*Overall exposure level for pong-server.service: \([0-9.]*\).*/\1/p')"
echo "systemd exposure level of pong-server.service: $exposure (0 safest, 10 least)"
awk -v e="$exposure" 'BEGIN { exit !(e != "" && e + 0 <= 2.0) }' ||
  fail "the unit's exposure level is ${exposure:-unknown}, above 2.0"

# apt resolves every dependency of the three packages from this machine's archive.
if [ "$(id -u)" -eq 0 ]; then
  apt-get install --simulate --no-install-recommends "$(deb pong-server)" "$(deb bootstrap-agent)" \
    "$(deb libpong-client-dev)" "$(deb python3-pong-client)" >"$work/apt.log" 2>&1 || { cat "$work/apt.log"; fail "apt cannot install the packages"; }
fi

if [ "$failures" -ne 0 ]; then
  echo "$failures check(s) failed"
  exit 1
fi
echo "the four Debian packages hold and depend on what they should"
