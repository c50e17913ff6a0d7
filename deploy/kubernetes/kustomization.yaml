# kubectl apply -k deploy/kubernetes   (after replacing secret.example.yaml's values,
# or creating the radarplace-tokens Secret yourself and dropping it from this list)
apiVersion: kustomize.config.k8s.io/v1beta1
kind: Kustomization
namespace: radarplace
resources:
  - namespace.yaml
  - config.yaml
  - secret.example.yaml
  - models.yaml
  - embedding.yaml
  - map.yaml
# Operators' dashboard and alerts (monitoring/): a Grafana dashboard ConfigMap labelled
# for Grafana's dashboard sidecar, and the Prometheus rules as a ConfigMap to mount
# into Prometheus's rule_files (docs/operations.md shows a PrometheusRule for
# prometheus-operator instead).
configMapGenerator:
  - name: radarplace-grafana-dashboard
    files:
      - monitoring/radarplace-dashboard.json
    options:
      labels:
        grafana_dashboard: "1"
  - name: radarplace-alerts
    files:
      - monitoring/radarplace-alerts.yaml
    options:
      labels:
        prometheus_rule: "1"
images:
  - name: radarplace
    newTag: "0.1"
