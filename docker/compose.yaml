# The world service, an experiment against it and a spectator recording it, over the compose
# network; everything they write goes to the volume `results` (/data in each container).
#
#   docker compose -f docker/compose.yaml up                       server, fig5, spectator
#   docker compose -f docker/compose.yaml --profile swarm up server swarm-1 swarm-2 swarm-3
#
# podman-compose 1.0.3 (Debian 12) knows no profiles and no healthy condition: name the
# services to start, server first (docker/test.sh shows the order). docker/README.md has more.

x-image: &image
  build:
    context: ..
    dockerfile: docker/Dockerfile
    target: agent
  image: localhost/pong-agent

# Every client of the server; the server's address is its service name.
x-client: &client
  <<: *image
  volumes:
    - results:/data
  depends_on:
    server:
      condition: service_healthy

# One agent of the swarm profile: a training run of 10 episodes, its CSV in /data.
x-swarm-agent: &swarm-agent
  <<: *client
  profiles: [swarm]

services:
  server:
    build:
      context: ..
      dockerfile: docker/Dockerfile
      target: server
    image: localhost/pong-server
    # The image's default, spelt out: the 0.0.0.0 binds are explicit flags, and so is
    # --insecure, which a non-loopback bind without CURVE needs (docs/SECURITY.md). The ports
    # are published on the host's loopback only.
    command: ["--bind", "tcp://0.0.0.0:5555", "--stream", "tcp://0.0.0.0:5556", "--insecure",
              "--log-level", "warn"]
    ports:
      - "127.0.0.1:5555:5555"
      - "127.0.0.1:5556:5556"

  # Fig. 5 in small: 4 trials of each agent (random, full, leave-one-in, leave-one-out);
  # summary.json, trials.csv and fig5.png in /data/fig5.
  fig5:
    <<: *client
    command: ["experiment", "fig5", "--trials", "4", "--jobs", "2", "--no-progress",
              "--server", "tcp://server:5555", "--out", "/data/fig5"]

  # Records the first world the experiment opens as PNG frames in /data/spectator. It waits
  # (up to 60 s) for that world to exist, since it may start before the experiment does.
  spectator:
    <<: *client
    entrypoint: ["sh", "-c"]
    command:
      - >-
        for attempt in $$(seq 60); do
        pong-view --server tcp://server:5555 --stream tcp://server:5556
        --record /data/spectator --frames 200 --idle-timeout-ms 30000 && exit 0;
        sleep 1; done; exit 1

  swarm-1:
    <<: *swarm-agent
    command: ["train", "--server", "tcp://server:5555", "--episodes", "10", "--seed", "1",
              "--csv", "/data/swarm-seed-1.csv"]
  swarm-2:
    <<: *swarm-agent
    command: ["train", "--server", "tcp://server:5555", "--episodes", "10", "--seed", "2",
              "--csv", "/data/swarm-seed-2.csv"]
  swarm-3:
    <<: *swarm-agent
    command: ["train", "--server", "tcp://server:5555", "--episodes", "10", "--seed", "3",
              "--csv", "/data/swarm-seed-3.csv"]

volumes:
  results:
