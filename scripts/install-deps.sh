#!/usr/bin/env bash
# Installs the Debian 12 packages of the project.
#
#   scripts/install-deps.sh          everything: what the project builds, tests and plots with,
#                                    and what the deployment tests use (scripts/test.sh, CI)
#   scripts/install-deps.sh --main   only what the main job needs (scripts/demo.sh): the
#                                    packages CMake's configure step requires, and gnuplot for
#                                    the figures
#
# Beyond the main set, the full set adds OpenCV (pong-view, the only part that uses it),
# clang-format, clang-tidy-14 (scripts/lint.sh), clang-14 with libclang-rt-14-dev (the
# sanitizer and libFuzzer build of scripts/sanitize.sh), Python with pytest (the Python client's
# tests), dpkg-dev (CPack's dependency list), systemd (systemd-analyze checks the unit),
# slurm-wlm and munge (a one-node Slurm cluster, deploy/slurm/test.sh), and podman,
# podman-compose, runc, debootstrap and the dnsname CNI plugin (service names on the compose
# network) for the container test (docker/test.sh), and chromium, chromium-driver and
# python3-selenium, which run pong-web's page in a headless browser (tests/web). libboost-dev
# brings Boost.Beast (header-only, for pong-web and the metrics endpoints), libhdf5-dev the
# Minari-layout datasets (dataset/), read back by python3-h5py; libssl-dev pong-web's TLS
# (Boost.Beast's ssl_stream over OpenSSL) and openssl the certificates of its TLS test; python3-prometheus-client's
# parser checks the metrics endpoints' text format.
set -euo pipefail

MAIN=(
  build-essential cmake pkg-config
  libeigen3-dev libzmq3-dev cppzmq-dev libprotobuf-dev protobuf-compiler
  libgtest-dev libgmock-dev libbenchmark-dev libcli11-dev libspdlog-dev libfmt-dev
  nlohmann-json3-dev libboost-math-dev libboost-context-dev libboost-dev libhdf5-dev
  libssl-dev openssl gnuplot-nox
)
REST=(
  libopencv-dev clang-format clang-tidy-14 clang-14 libclang-rt-14-dev
  python3 python3-zmq python3-protobuf python3-numpy python3-pytest
  chromium chromium-driver python3-selenium python3-h5py python3-prometheus-client
  dpkg-dev systemd slurm-wlm munge
  podman podman-compose runc debootstrap golang-github-containernetworking-plugin-dnsname
)

case "${1:-}" in
  --main) PACKAGES=("${MAIN[@]}") ;;
  "") PACKAGES=("${MAIN[@]}" "${REST[@]}") ;;
  *)
    echo "usage: $0 [--main]   (--main: only the packages of the main job, scripts/demo.sh)" >&2
    exit 2
    ;;
esac

SUDO=""
[ "$(id -u)" -eq 0 ] || SUDO="sudo"
export DEBIAN_FRONTEND=noninteractive
$SUDO apt-get update -qq
$SUDO apt-get install -y -qq --no-install-recommends "${PACKAGES[@]}" >/dev/null
