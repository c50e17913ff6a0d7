# promtool test rules: each alert fires on the series that should raise it, after its
# `for`, and stays quiet on a healthy fleet. Run by tests/deploy/monitoring_test.py.
rule_files:
  - ../../deploy/kubernetes/monitoring/radarplace-alerts.yaml
evaluation_interval: 1m
tests:
  # 10% of LocalizeScan calls UNAVAILABLE; GetRoute's NOT_FOUNDs are callers' mistakes.
  - interval: 1m
    input_series:
      - series: 'radarplace_requests_total{instance="map-0",method="MapService/LocalizeScan",code="OK"}'
        values: '0+90x30'
      - series: 'radarplace_requests_total{instance="map-0",method="MapService/LocalizeScan",code="UNAVAILABLE"}'
        values: '0+10x30'
      - series: 'radarplace_requests_total{instance="map-0",method="MapService/GetRoute",code="OK"}'
        values: '0+10x30'
      - series: 'radarplace_requests_total{instance="map-0",method="MapService/GetRoute",code="NOT_FOUND"}'
        values: '0+10x30'
    alert_rule_test:
      - eval_time: 8m
        alertname: RadarplaceHighErrorRate
        exp_alerts: []
      - eval_time: 20m
        alertname: RadarplaceHighErrorRate
        exp_alerts:
          - exp_labels:
              severity: page
              method: MapService/LocalizeScan
            exp_annotations:
              summary: "MapService/LocalizeScan: 10% of calls fail on the server side"
              description: >-
                More than 5% of MapService/LocalizeScan calls end UNAVAILABLE, INTERNAL,
                DEADLINE_EXCEEDED, RESOURCE_EXHAUSTED, DATA_LOSS or UNKNOWN. RESOURCE_EXHAUSTED:
                the pods are out of gRPC threads or embedding queue (scale out, see docs/scaling.md);
                UNAVAILABLE from a map shard: its embedding target is down.
      - eval_time: 20m
        alertname: RadarplaceRoutesUnavailable
        exp_alerts: []

  # Stream messages: p99 in the 0.4096 s bucket (buckets double from 100 µs), while
  # LocalizeScan stays fast and the whole-stream call (minutes long) is ignored.
  - interval: 1m
    input_series:
      - series: 'radarplace_request_seconds_bucket{method="MapService/LocalizeStream.message",le="0.2048"}'
        values: '0+50x30'
      - series: 'radarplace_request_seconds_bucket{method="MapService/LocalizeStream.message",le="0.4096"}'
        values: '0+100x30'
      - series: 'radarplace_request_seconds_bucket{method="MapService/LocalizeStream.message",le="+Inf"}'
        values: '0+100x30'
      - series: 'radarplace_request_seconds_bucket{method="MapService/LocalizeScan",le="0.0032"}'
        values: '0+100x30'
      - series: 'radarplace_request_seconds_bucket{method="MapService/LocalizeScan",le="+Inf"}'
        values: '0+100x30'
      - series: 'radarplace_request_seconds_bucket{method="MapService/LocalizeStream",le="+Inf"}'
        values: '0+1x30'
    alert_rule_test:
      - eval_time: 5m
        alertname: RadarplaceLocalizeLatencyHigh
        exp_alerts: []
      - eval_time: 20m
        alertname: RadarplaceLocalizeLatencyHigh
        exp_alerts:
          - exp_labels:
              severity: page
              method: MapService/LocalizeStream.message
            exp_annotations:
              summary: "MapService/LocalizeStream.message p99 is 405.5ms"
              description: >-
                The 99th percentile of MapService/LocalizeStream.message has been above 250 ms (one radar
                sweep) for 10 minutes. Look at the embedding queue and batch sizes on the
                radarplace dashboard; add embedding pods if the queue grows.

  # map-1 never finishes loading; map-0 loads in 3 minutes.
  - interval: 1m
    input_series:
      - series: 'radarplace_serving{instance="map-0"}'
        values: '0 0 0 1x30'
      - series: 'radarplace_serving{instance="map-1"}'
        values: '0x30'
    alert_rule_test:
      - eval_time: 9m
        alertname: RadarplaceNotServing
        exp_alerts: []
      - eval_time: 15m
        alertname: RadarplaceNotServing
        exp_alerts:
          - exp_labels:
              severity: page
              instance: map-1
            exp_annotations:
              summary: "map-1 has not been SERVING for 10 minutes"
              description: >-
                Health answers NOT_SERVING: the model or the routes have not finished loading.
                Its log names what it is loading; a map shard with a large data volume may need
                a longer startup window.

  # map-1 gets 0.5 localizations/s for a route it does not hold; map-0 one stray a minute.
  - interval: 1m
    input_series:
      - series: 'radarplace_requests_total{instance="map-1",method="MapService/LocalizeStream",code="NOT_FOUND"}'
        values: '0+30x40'
      - series: 'radarplace_requests_total{instance="map-0",method="MapService/LocalizeScan",code="NOT_FOUND"}'
        values: '0+1x40'
    alert_rule_test:
      - eval_time: 30m
        alertname: RadarplaceRoutesUnavailable
        exp_alerts:
          - exp_labels:
              severity: warning
              instance: map-1
            exp_annotations:
              summary: "map-1: 500m/s localizations for routes it does not hold"
              description: >-
                Vehicles keep localizing against routes this shard does not hold. Compare
                `radarplace-client routes list` with the fleet's route ids; after a shard was
                added or removed, move routes with a placement file (docs/scaling.md).
      - eval_time: 30m
        alertname: RadarplaceHighErrorRate
        exp_alerts: []

  # 30% accepted at 2 answers/s for an hour, then none answered at all (night: no alert).
  - interval: 1m
    input_series:
      - series: 'radarplace_localizations_total{instance="map-0",accepted="true"}'
        values: '0+36x60 2160x60'
      - series: 'radarplace_localizations_total{instance="map-0",accepted="false"}'
        values: '0+84x60 5040x60'
    alert_rule_test:
      - eval_time: 30m
        alertname: RadarplaceAcceptanceLow
        exp_alerts: []
      - eval_time: 55m
        alertname: RadarplaceAcceptanceLow
        exp_alerts:
          - exp_labels:
              severity: warning
            exp_annotations:
              summary: "only 30% of localizations are accepted"
              description: >-
                Fewer than half the answered localizations pass their route's acceptance
                thresholds. Teach the affected routes again (radarplace-client teach --replace
                --calibrate) once the cause is known.
      - eval_time: 110m
        alertname: RadarplaceAcceptanceLow
        exp_alerts: []

  # A healthy fleet: nothing fires.
  - interval: 1m
    input_series:
      - series: 'radarplace_serving{instance="map-0"}'
        values: '1x60'
      - series: 'radarplace_requests_total{instance="map-0",method="MapService/LocalizeStream.message",code="OK"}'
        values: '0+240x60'
      - series: 'radarplace_request_seconds_bucket{instance="map-0",method="MapService/LocalizeStream.message",le="0.0128"}'
        values: '0+240x60'
      - series: 'radarplace_request_seconds_bucket{instance="map-0",method="MapService/LocalizeStream.message",le="+Inf"}'
        values: '0+240x60'
      - series: 'radarplace_localizations_total{instance="map-0",accepted="true"}'
        values: '0+200x60'
      - series: 'radarplace_localizations_total{instance="map-0",accepted="false"}'
        values: '0+40x60'
    alert_rule_test:
      - eval_time: 59m
        alertname: RadarplaceHighErrorRate
        exp_alerts: []
      - eval_time: 59m
        alertname: RadarplaceLocalizeLatencyHigh
        exp_alerts: []
      - eval_time: 59m
        alertname: RadarplaceNotServing
        exp_alerts: []
      - eval_time: 59m
        alertname: RadarplaceRoutesUnavailable
        exp_alerts: []
      - eval_time: 59m
        alertname: RadarplaceAcceptanceLow
        exp_alerts: []
