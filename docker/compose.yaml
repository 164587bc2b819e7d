# The world service, an experiment against it and a spectator recording it, over the compose
# network, with CURVE: every connection is encrypted and every client authenticated by its key.
# Everything the clients write goes to the volume `results` (/data in each container); the keys
# live in the volume `keys` (/keys), made by the one-shot service `keys` on the first run.
#
#   docker compose -f docker/compose.yaml up                 keys, server, prometheus, fig5,
#                                                             spectator, web
#   docker compose -f docker/compose.yaml --profile swarm up server swarm-1 swarm-2 swarm-3
#
# podman-compose 1.0.3 (Debian 12) knows no profiles and no depends_on conditions: name the
# services to start, in order (keys to its end, server until healthy, then the clients), as
# docker/test.sh does. docker/README.md has more.

x-image: &image
  build:
    context: ..
    dockerfile: docker/Dockerfile
    target: agent
  image: localhost/pong-agent

# Every client of the server: the server's address is its service name; the keys are mounted
# read-only, and each client adds its own secret key (clients/ROLE.key) to these flags.
x-client: &client
  <<: *image
  volumes:
    - results:/data
    - keys:/keys:ro
  depends_on:
    server:
      condition: service_healthy

# One agent of the swarm profile: a training run of 10 episodes, its CSV in /data. The swarm
# agents share the role `swarm`: one key, so one client with one quota on the server.
x-swarm-agent: &swarm-agent
  <<: *client
  profiles: [swarm]

services:
  # The server's key pair and one pair per client role (agent, spectator, swarm; probe for the
  # health check and a person's tools), once per volume: a rerun keeps them. It exits when done.
  keys:
    <<: *image
    entrypoint: ["pong-make-keys"]
    command: ["/keys", "agent", "spectator", "swarm", "probe"]
    volumes:
      - keys:/keys

  server:
    build:
      context: ..
      dockerfile: docker/Dockerfile
      target: server
    image: localhost/pong-server
    # The 0.0.0.0 binds are explicit flags, with CURVE: its secret key, the clients' public
    # keys (the *.pub of /keys/clients) and the spectator's as an operator's, which may list
    # every client's worlds (pong-view picks the experiment's first). The image's health check
    # finds the probe's key in /keys. The ports are published on the host's loopback only; the
    # metrics (9464, plain HTTP) are for the compose network's Prometheus alone.
    command: ["--bind", "tcp://0.0.0.0:5555", "--stream", "tcp://0.0.0.0:5556",
              "--curve-secret-key", "/keys/server.key", "--authorized-keys", "/keys/clients",
              "--operator-keys", "/keys/clients/spectator.pub", "--log-level", "warn",
              "--metrics", "0.0.0.0:9464", "--metrics-allow-remote"]
    volumes:
      - keys:/keys:ro
    ports:
      - "127.0.0.1:5555:5555"
      - "127.0.0.1:5556:5556"
    depends_on:
      keys:
        condition: service_completed_successfully

  # Fig. 5 in small: 4 trials of each agent (random, full, leave-one-in, leave-one-out);
  # summary.json, trials.csv and fig5.png in /data/fig5; its progress as metrics on 9465.
  fig5:
    <<: *client
    command: ["experiment", "fig5", "--trials", "4", "--jobs", "2", "--no-progress",
              "--server", "tcp://server:5555", "--out", "/data/fig5",
              "--server-public-key", "/keys/server.pub",
              "--client-secret-key", "/keys/clients/agent.key",
              "--metrics", "0.0.0.0:9465", "--metrics-allow-remote"]

  # Prometheus (Debian's package) scraping the server and fig5 every 5 s, with the alert rules
  # of docker/prometheus/alerts.yml: http://127.0.0.1:9090/ on the host (docs/DEPLOY.md).
  prometheus:
    build:
      context: ..
      dockerfile: docker/Dockerfile
      target: prometheus
    image: localhost/pong-prometheus
    ports:
      - "127.0.0.1:9090:9090"
    depends_on:
      server:
        condition: service_healthy

  # Records the first world the experiment opens as PNG frames in /data/spectator. It waits
  # (up to 5 min) for that world to exist, since it may start before the experiment does.
  spectator:
    <<: *client
    entrypoint: ["sh", "-c"]
    command:
      - >-
        for attempt in $$(seq 300); do
        pong-view --server tcp://server:5555 --stream tcp://server:5556
        --server-public-key /keys/server.pub --client-secret-key /keys/clients/spectator.key
        --record /data/spectator --frames 200 --idle-timeout-ms 30000 && exit 0;
        sleep 1; done; exit 1

  # pong-web: the live page at http://127.0.0.1:8080/ on the host (docs/WEB.md). It listens on
  # its container's every address (--insecure: the compose network is not loopback), published
  # on the host's loopback only, and lists every client's worlds with the spectator's key.
  web:
    <<: *client
    entrypoint: ["pong-web"]
    command: ["--server", "tcp://server:5555", "--stream", "tcp://server:5556",
              "--listen", "0.0.0.0:8080", "--insecure",
              "--server-public-key", "/keys/server.pub",
              "--client-secret-key", "/keys/clients/spectator.key"]
    ports:
      - "127.0.0.1:8080:8080"

  swarm-1:
    <<: *swarm-agent
    command: ["train", "--server", "tcp://server:5555", "--episodes", "10", "--seed", "1",
              "--csv", "/data/swarm-seed-1.csv",
              "--server-public-key", "/keys/server.pub",
              "--client-secret-key", "/keys/clients/swarm.key"]
  swarm-2:
    <<: *swarm-agent
    command: ["train", "--server", "tcp://server:5555", "--episodes", "10", "--seed", "2",
              "--csv", "/data/swarm-seed-2.csv",
              "--server-public-key", "/keys/server.pub",
              "--client-secret-key", "/keys/clients/swarm.key"]
  swarm-3:
    <<: *swarm-agent
    command: ["train", "--server", "tcp://server:5555", "--episodes", "10", "--seed", "3",
              "--csv", "/data/swarm-seed-3.csv",
              "--server-public-key", "/keys/server.pub",
              "--client-secret-key", "/keys/clients/swarm.key"]

volumes:
  results:
  keys:
