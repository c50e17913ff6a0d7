apiVersion: v1
kind: Namespace
metadata:
  name: radarplace
  labels:
    app.kubernetes.io/part-of: radarplace
