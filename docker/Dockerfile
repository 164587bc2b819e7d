# Images of the Pong world service and the bootstrapping agent, from the Debian packages that
# CPack makes (cmake/PongPackaging.cmake), and a Prometheus for the compose file. The stages:
#   build       compiles the project on Debian 12 and runs CPack (the .debs end up in stage `debs`)
#   prometheus  Debian's prometheus with docker/prometheus/ (scrape configuration, alert rules)
#   agent       the runtime: the packages installed with apt-get, bootstrap-agent and its tools
#   server      the same layers, running pong-server, with a HEALTHCHECK (the default target)
#
#   docker build -f docker/Dockerfile -t pong-server .                 (from the repository root)
#   docker build -f docker/Dockerfile --target agent -t pong-agent .
#
# Packages built elsewhere (e.g. by the host's build: `cpack -B DIR`) replace the build stage
# with --build-context debs=DIR (docker buildx, podman 4.3): nothing is compiled then.
# BASE_IMAGE is any Debian 12 image; podman without a registry uses a local debootstrap one.
ARG BASE_IMAGE=debian:bookworm-slim

FROM ${BASE_IMAGE} AS build
RUN apt-get update -qq \
 && DEBIAN_FRONTEND=noninteractive apt-get install -y -qq --no-install-recommends \
      build-essential cmake pkg-config file dpkg-dev \
      libeigen3-dev libopencv-dev libzmq3-dev cppzmq-dev libprotobuf-dev protobuf-compiler \
      libcli11-dev libspdlog-dev libfmt-dev nlohmann-json3-dev libboost-math-dev libboost-dev \
      libhdf5-dev >/dev/null \
 && rm -rf /var/lib/apt/lists/*
WORKDIR /src
# The whole source tree but the build outputs (.dockerignore).
COPY . .
RUN cmake -S . -B /build -DCMAKE_BUILD_TYPE=Release -DP2P_BUILD_TESTS=OFF >/dev/null \
 && cmake --build /build -j"$(nproc)" \
 && cpack --config /build/CPackConfig.cmake -B /debs >/dev/null

# The .debs at the root of a stage of their own, as in a directory given with --build-context.
FROM scratch AS debs
COPY --from=build /debs/*.deb /

# Prometheus for docker/compose.yaml: Debian's package (its promtool too), with the scrape
# configuration and alert rules of docker/prometheus/. The package's scripts would start the
# service: policy-rc.d forbids it while the image is built.
FROM ${BASE_IMAGE} AS prometheus
RUN printf '#!/bin/sh\nexit 101\n' >/usr/sbin/policy-rc.d && chmod +x /usr/sbin/policy-rc.d \
 && apt-get update -qq \
 && DEBIAN_FRONTEND=noninteractive apt-get install -y -qq --no-install-recommends prometheus >/dev/null \
 && apt-get clean \
 && rm -rf /var/lib/apt/lists/* /usr/sbin/policy-rc.d
COPY docker/prometheus/prometheus.yml docker/prometheus/alerts.yml docker/prometheus/alerts_test.yml \
     /etc/prometheus/
USER prometheus
EXPOSE 9090
ENTRYPOINT ["prometheus"]
CMD ["--config.file=/etc/prometheus/prometheus.yml", "--storage.tsdb.path=/var/lib/prometheus/metrics2", \
     "--web.listen-address=0.0.0.0:9090"]

FROM ${BASE_IMAGE} AS agent
# /data: the outputs. /keys: where a volume of CURVE keys goes (pong-make-keys); a new volume
# takes this directory's owner and mode, so the keys are the user pong's alone.
RUN groupadd --gid 10001 pong \
 && useradd --uid 10001 --gid pong --create-home --shell /usr/sbin/nologin pong \
 && install -d -o pong -g pong /data \
 && install -d -o pong -g pong -m 0700 /keys
# apt-get resolves the packages' own dependencies (dpkg-shlibdeps): a missing one fails here.
# gnuplot-nox is the agent package's recommendation, needed for the experiment's plots.
COPY --from=debs pong-server_*.deb bootstrap-agent_*.deb /tmp/debs/
RUN cd /tmp/debs \
 && apt-get update -qq \
 && DEBIAN_FRONTEND=noninteractive apt-get install -y -qq --no-install-recommends \
      ./*.deb gnuplot-nox >/dev/null \
 && apt-get clean \
 && rm -rf /tmp/debs /var/lib/apt/lists/*
# The key maker of the compose file's one-shot service, and the server's health probe.
COPY docker/make-keys.sh /usr/local/bin/pong-make-keys
COPY docker/health-probe.sh /usr/local/bin/pong-health-probe
USER pong
WORKDIR /data
ENTRYPOINT ["bootstrap-agent"]
CMD ["--help"]

FROM agent AS server
# 5555: requests (ROUTER); 5556: the frame stream (PUB).
EXPOSE 5555 5556
# The server listens on loopback unless told otherwise: here the flags say 0.0.0.0, plain
# (--insecure); docker/compose.yaml replaces them with CURVE's.
ENTRYPOINT ["pong-server"]
CMD ["--bind", "tcp://0.0.0.0:5555", "--stream", "tcp://0.0.0.0:5556", "--insecure"]
# A real question: a pong.v1 handshake (version, encodings, limits), no world opened; with
# the CURVE keys of /keys when they are there, plain otherwise.
HEALTHCHECK --interval=10s --timeout=5s --start-period=5s --retries=3 CMD ["pong-health-probe"]
