# promtool test rules: each alert of alerts.yml fires on series made to trip it, and not on
# healthy ones.
rule_files:
  - alerts.yml
evaluation_interval: 15s
tests:
  - interval: 15s
    input_series:
      - series: 'up{job="pong-server", instance="server:9464"}'
        values: "1 1 0 0 0 0 0 0"
      - series: 'pong_server_handshake_failures_total{instance="server:9464", socket="request", reason="auth"}'
        values: "0 0 0 3 3 3 3 3"
      - series: 'pong_server_handshake_failures_total{instance="server:9464", socket="request", reason="lost"}'
        values: "0 5 10 15 20 25 30 35"
      - series: 'pong_server_queued_reply_bytes{instance="server:9464"}'
        values: "0 0 250 250 250 250 250 250"
      - series: 'pong_server_queued_reply_bytes_limit{instance="server:9464"}'
        values: "256 256 256 256 256 256 256 256"
      - series: 'pong_server_quota_refusals_total{instance="server:9464"}'
        values: "0 0 0 0 0 4 4 4"
    alert_rule_test:
      - eval_time: 15s
        alertname: PongServerDown
        exp_alerts: []
      - eval_time: 105s
        alertname: PongServerDown
        exp_alerts:
          - exp_labels: {severity: critical, job: pong-server, instance: "server:9464"}
            exp_annotations:
              summary: "pong-server server:9464 has not answered a scrape for 1 minute"
              description: >-
                The process is gone, or its --metrics endpoint is unreachable: check the
                container or unit, and its log.
      - eval_time: 30s
        alertname: PongAuthenticationFailures
        exp_alerts: []  # the connections lost during their handshake are no authentication failures
      - eval_time: 60s
        alertname: PongAuthenticationFailures
        exp_alerts:
          - exp_labels: {severity: warning, instance: "server:9464"}
            exp_annotations:
              summary: "pong-server server:9464 refused CURVE handshakes in the last 5 minutes"
              description: >-
                Clients with a key not in --authorized-keys (reason auth; the server's log names
                the key and the address) or with another server public key (server_key): a
                client misconfigured, or someone trying keys.
      - eval_time: 45s
        alertname: PongReplyQueueFull
        exp_alerts: []  # over 90% for 15 s only
      - eval_time: 105s
        alertname: PongReplyQueueFull
        exp_alerts:
          - exp_labels: {severity: warning, instance: "server:9464"}
            exp_annotations:
              summary: "pong-server server:9464 holds over 90% of --max-total-queued-bytes in unread replies"
              description: >-
                Clients do not read their replies; beyond the limit every client's requests are
                refused with RESOURCE_EXHAUSTED.
      - eval_time: 60s
        alertname: PongQuotaRefusals
        exp_alerts: []
      - eval_time: 90s
        alertname: PongQuotaRefusals
        exp_alerts:
          - exp_labels: {severity: warning, instance: "server:9464"}
            exp_annotations:
              summary: "pong-server server:9464 refused requests over its pipelining limits in the last 5 minutes"
              description: >-
                A client holds too many replies unread (--max-pipelined-requests,
                --max-queued-bytes) or all clients together too many bytes
                (--max-total-queued-bytes).
