# Bearer tokens, "<token> <role> [name]" per line (roles: vehicle, operator). The
# embedding replicas accept the map shards' token; the shards present it as
# EMBEDDING_TOKEN. Replace every value before applying:
#   kubectl -n radarplace create secret generic radarplace-tokens \
#     --from-file=tokens.txt=./tokens.txt --from-literal=embedding-token=<operator token>
apiVersion: v1
kind: Secret
metadata:
  name: radarplace-tokens
  namespace: radarplace
  labels:
    app.kubernetes.io/part-of: radarplace
type: Opaque
stringData:
  tokens.txt: |
    # token                          role      name
    REPLACE-ME-operator-token        operator  operations
    REPLACE-ME-map-shard-token       operator  map-shards
    REPLACE-ME-vehicle-fleet-token   vehicle   fleet
  embedding-token: REPLACE-ME-map-shard-token
