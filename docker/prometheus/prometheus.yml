# Prometheus of docker/compose.yaml: scrapes pong-server and the fig5 experiment over the
# compose network and evaluates alerts.yml. `promtool check config` checks it (docker/test.sh).
global:
  # Short, so that an experiment of a minute gives a curve: raise it for long runs.
  scrape_interval: 5s
  evaluation_interval: 5s

rule_files:
  - /etc/prometheus/alerts.yml

scrape_configs:
  - job_name: pong-server
    static_configs:
      - targets: ["server:9464"]
  # Serves only while the experiment runs: its target is down before and after.
  - job_name: bootstrap-agent
    static_configs:
      - targets: ["fig5:9465"]
