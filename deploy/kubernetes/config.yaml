# Settings shared by the embedding replicas and the map shards, read as environment
# variables and expanded into the servers' flags ($(VAR) in the pods' args). The
# values are the ones docs/scaling.md derives for 1,000 vehicles at 4 Hz.
apiVersion: v1
kind: ConfigMap
metadata:
  name: radarplace-config
  namespace: radarplace
  labels:
    app.kubernetes.io/part-of: radarplace
data:
  # Embedding replicas: one network call per batch of up to MAX_BATCH images, waiting
  # at most MAX_QUEUE_DELAY_US for the batch to fill; TORCH_THREADS matches the CPU limit.
  TORCH_THREADS: "4"
  MAX_BATCH: "16"
  MAX_QUEUE_DELAY_US: "4000"
  MAX_QUEUE: "256"
  EMBED_WORKERS: "1"
  # Free tensor buffers a process keeps for its next batch (lib/model/tensor_memory_pool.h),
  # in MiB: well inside the embedding pod's 2 GiB limit, beside the working set.
  RADARPLACE_TENSOR_POOL_MB: "512"
  # Map shards: FAISS candidates ordered by RANK_BY (below), and the default
  # acceptance thresholds for routes uploaded without calibration (0 = none).
  LOCALIZE_CANDIDATES: "50"
  # Candidate order: kl (the paper's) or cosine; compare both with `radarplace eval`
  # on the fleet's own forays before switching (docs/services.md).
  RANK_BY: "kl"
  MAX_KL: "0"
  MAX_UNCERTAINTY: "0"
  # gRPC request threads: in-flight calls beyond this are refused (RESOURCE_EXHAUSTED).
  GRPC_THREADS: "64"
  # What clients pass as --target: every shard, in this order (the order does not
  # matter for rendezvous hashing, but the names must match exactly).
  MAP_SHARDS: >-
    radarplace-map-0.radarplace-map.radarplace.svc.cluster.local:50051,radarplace-map-1.radarplace-map.radarplace.svc.cluster.local:50051,radarplace-map-2.radarplace-map.radarplace.svc.cluster.local:50051,radarplace-map-3.radarplace-map.radarplace.svc.cluster.local:50051,radarplace-map-4.radarplace-map.radarplace.svc.cluster.local:50051,radarplace-map-5.radarplace-map.radarplace.svc.cluster.local:50051,radarplace-map-6.radarplace-map.radarplace.svc.cluster.local:50051,radarplace-map-7.radarplace-map.radarplace.svc.cluster.local:50051
  # Shards each route lives on (clients pass it as --replicas): uploads go to all of
  # them, localization to one, failing over when it is down.
  MAP_REPLICAS: "2"
  # Routes pinned to a shard, "route_id shard_target" per line (see client/shard_map.h).
  placement.txt: |
    # route_id   shard
