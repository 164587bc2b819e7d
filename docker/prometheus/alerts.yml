# Alerts on pong-server's metrics (docs/METRICS.md). Checked by `promtool check rules` and
# `promtool test rules alerts_test.yml` (docker/test.sh).
groups:
  - name: pong-server
    rules:
      - alert: PongServerDown
        expr: up{job="pong-server"} == 0
        for: 1m
        labels:
          severity: critical
        annotations:
          summary: "pong-server {{ $labels.instance }} has not answered a scrape for 1 minute"
          description: >-
            The process is gone, or its --metrics endpoint is unreachable: check the container
            or unit, and its log.

      - alert: PongAuthenticationFailures
        expr: >-
          sum by (instance) (increase(pong_server_handshake_failures_total{reason=~"auth|server_key"}[5m])) > 0
        labels:
          severity: warning
        annotations:
          summary: "pong-server {{ $labels.instance }} refused CURVE handshakes in the last 5 minutes"
          description: >-
            Clients with a key not in --authorized-keys (reason auth; the server's log names the
            key and the address) or with another server public key (server_key): a client
            misconfigured, or someone trying keys.

      - alert: PongReplyQueueFull
        expr: pong_server_queued_reply_bytes / pong_server_queued_reply_bytes_limit > 0.9
        for: 1m
        labels:
          severity: warning
        annotations:
          summary: "pong-server {{ $labels.instance }} holds over 90% of --max-total-queued-bytes in unread replies"
          description: >-
            Clients do not read their replies; beyond the limit every client's requests are
            refused with RESOURCE_EXHAUSTED.

      - alert: PongQuotaRefusals
        expr: increase(pong_server_quota_refusals_total[5m]) > 0
        labels:
          severity: warning
        annotations:
          summary: "pong-server {{ $labels.instance }} refused requests over its pipelining limits in the last 5 minutes"
          description: >-
            A client holds too many replies unread (--max-pipelined-requests, --max-queued-bytes)
            or all clients together too many bytes (--max-total-queued-bytes).
