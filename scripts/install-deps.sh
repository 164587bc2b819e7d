#!/usr/bin/env bash
# Installs the Debian 12 packages the project builds, tests and plots with, and those the
# deployment tests use: dpkg-dev (CPack's dependency list), systemd (systemd-analyze checks
# the unit), slurm-wlm and munge (a one-node Slurm cluster, deploy/slurm/test.sh), clang-14
# with libclang-rt-14-dev (the sanitizer and libFuzzer build of scripts/sanitize.sh), and
# podman, podman-compose, runc, debootstrap and the dnsname CNI plugin (service names on the
# compose network) for the container test (docker/test.sh); libhdf5-dev, python3-h5py (the
# Minari-layout datasets, dataset/) and python3-prometheus-client (its parser checks the metrics
# endpoint's text format).
set -euo pipefail
SUDO=""
[ "$(id -u)" -eq 0 ] || SUDO="sudo"
export DEBIAN_FRONTEND=noninteractive
$SUDO apt-get update -qq
$SUDO apt-get install -y -qq --no-install-recommends \
  build-essential cmake pkg-config clang-format clang-14 libclang-rt-14-dev \
  libeigen3-dev libopencv-dev libzmq3-dev cppzmq-dev libprotobuf-dev protobuf-compiler \
  libgtest-dev libgmock-dev libbenchmark-dev libcli11-dev libspdlog-dev libfmt-dev \
  nlohmann-json3-dev libboost-math-dev libboost-context-dev \
  python3 python3-zmq python3-protobuf python3-numpy python3-pytest \
  libhdf5-dev python3-h5py python3-prometheus-client \
  gnuplot-nox \
  dpkg-dev systemd slurm-wlm munge \
  podman podman-compose runc debootstrap golang-github-containernetworking-plugin-dnsname >/dev/null
