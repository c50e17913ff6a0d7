# The trained model folder (`radarplace train` output), mounted read-only by every
# embedding replica. Fill it once, e.g. with a Job or `kubectl cp` into a pod that
# mounts it read-write; the model is ~10 MB (lite) to ~600 MB (VGG-19, d=4096).
apiVersion: v1
kind: PersistentVolumeClaim
metadata:
  name: radarplace-models
  namespace: radarplace
  labels:
    app.kubernetes.io/part-of: radarplace
spec:
  accessModes: ["ReadOnlyMany"]
  resources:
    requests:
      storage: 2Gi
