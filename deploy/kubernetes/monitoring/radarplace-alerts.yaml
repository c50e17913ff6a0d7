# Prometheus alerting rules for radarplace (a plain rules file: load it with
# rule_files, or from the radarplace-alerts ConfigMap the kustomization generates).
# Every metric here is exported by radarplace-server (server/metrics.h);
# tests/deploy/monitoring_test.py checks that and runs tests/deploy/alerts_test.yaml.
groups:
  - name: radarplace
    rules:
      # Codes that mean the service failed the caller. NOT_FOUND, INVALID_ARGUMENT,
      # UNAUTHENTICATED and the like are the caller's mistakes and page nobody here.
      - alert: RadarplaceHighErrorRate
        expr: |
          sum by (method) (rate(radarplace_requests_total{code=~"UNKNOWN|DEADLINE_EXCEEDED|RESOURCE_EXHAUSTED|INTERNAL|UNAVAILABLE|DATA_LOSS"}[5m]))
            / sum by (method) (rate(radarplace_requests_total[5m]))
            > 0.05
        for: 10m
        labels:
          severity: page
        annotations:
          summary: "{{ $labels.method }}: {{ $value | humanizePercentage }} of calls fail on the server side"
          description: >-
            More than 5% of {{ $labels.method }} calls end UNAVAILABLE, INTERNAL,
            DEADLINE_EXCEEDED, RESOURCE_EXHAUSTED, DATA_LOSS or UNKNOWN. RESOURCE_EXHAUSTED:
            the pods are out of gRPC threads or embedding queue (scale out, see docs/scaling.md);
            UNAVAILABLE from a map shard: its embedding target is down.

      # A 4 Hz radar sends a sweep every 250 ms: slower answers fall behind the vehicle.
      # The whole LocalizeStream call is left out (it lasts as long as the drive).
      - alert: RadarplaceLocalizeLatencyHigh
        expr: |
          histogram_quantile(0.99, sum by (method, le) (rate(radarplace_request_seconds_bucket{method=~"MapService/LocalizeScan|MapService/LocalizeStream.message|EmbeddingService/Embed"}[5m])))
            > 0.25
        for: 10m
        labels:
          severity: page
        annotations:
          summary: "{{ $labels.method }} p99 is {{ $value | humanizeDuration }}"
          description: >-
            The 99th percentile of {{ $labels.method }} has been above 250 ms (one radar
            sweep) for 10 minutes. Look at the embedding queue and batch sizes on the
            radarplace dashboard; add embedding pods if the queue grows.

      # radarplace_serving is 0 while the model and the routes load and after shutdown
      # began; the pod is then out of its Service (readiness), so this only says that it
      # does not come back.
      - alert: RadarplaceNotServing
        expr: radarplace_serving == 0
        for: 10m
        labels:
          severity: page
        annotations:
          summary: "{{ $labels.instance }} has not been SERVING for 10 minutes"
          description: >-
            Health answers NOT_SERVING: the model or the routes have not finished loading.
            Its log names what it is loading; a map shard with a large data volume may need
            a longer startup window.

      # Vehicles asking a shard for routes it does not hold: the route was deleted, never
      # uploaded, or lives elsewhere after the shard list changed (radarplace-client
      # routes list marks such routes; docs/scaling.md).
      - alert: RadarplaceRoutesUnavailable
        expr: |
          sum by (instance) (rate(radarplace_requests_total{method=~"MapService/LocalizeScan|MapService/LocalizeStream|MapService/GetRoute",code="NOT_FOUND"}[10m]))
            > 0.1
        for: 15m
        labels:
          severity: warning
        annotations:
          summary: "{{ $labels.instance }}: {{ $value | humanize }}/s localizations for routes it does not hold"
          description: >-
            Vehicles keep localizing against routes this shard does not hold. Compare
            `radarplace-client routes list` with the fleet's route ids; after a shard was
            added or removed, move routes with a placement file (docs/scaling.md).

      # Most answers rejected for long: the map no longer matches the world (works,
      # season, snow) or a sensor is degraded. A fleet-wide signal, not a per-route one.
      - alert: RadarplaceAcceptanceLow
        expr: |
          sum(rate(radarplace_localizations_total{accepted="true"}[15m]))
            / sum(rate(radarplace_localizations_total[15m]))
            < 0.5
          and sum(rate(radarplace_localizations_total[15m])) > 0.5
        for: 30m
        labels:
          severity: warning
        annotations:
          summary: "only {{ $value | humanizePercentage }} of localizations are accepted"
          description: >-
            Fewer than half the answered localizations pass their route's acceptance
            thresholds. Teach the affected routes again (radarplace-client teach --replace
            --calibrate) once the cause is known.
