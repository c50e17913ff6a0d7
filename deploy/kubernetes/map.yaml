# MapService shards: a StatefulSet, so shard i keeps its name
# (radarplace-map-i.radarplace-map...) and its own volume of routes across restarts.
# A route lives on one shard: clients pick it by rendezvous hashing of the route id
# over MAP_SHARDS (config.yaml) or by the placement file. Scaling the StatefulSet
# changes the shard list: see docs/scaling.md ("Adding a shard") before you do.
apiVersion: v1
kind: Service
metadata:
  name: radarplace-map
  namespace: radarplace
  labels:
    app.kubernetes.io/name: radarplace-map
    app.kubernetes.io/part-of: radarplace
spec:
  clusterIP: None
  # Shards are addressed one by one; a shard that is starting must still resolve
  # so that its clients get UNAVAILABLE for its routes only, not a DNS failure.
  publishNotReadyAddresses: true
  selector:
    app.kubernetes.io/name: radarplace-map
  ports:
    - name: grpc
      port: 50051
      targetPort: grpc
    - name: metrics
      port: 9090
      targetPort: metrics
---
apiVersion: apps/v1
kind: StatefulSet
metadata:
  name: radarplace-map
  namespace: radarplace
  labels:
    app.kubernetes.io/name: radarplace-map
    app.kubernetes.io/part-of: radarplace
spec:
  serviceName: radarplace-map
  replicas: 8
  podManagementPolicy: Parallel
  selector:
    matchLabels:
      app.kubernetes.io/name: radarplace-map
  template:
    metadata:
      labels:
        app.kubernetes.io/name: radarplace-map
        app.kubernetes.io/part-of: radarplace
      annotations:
        prometheus.io/scrape: "true"
        prometheus.io/port: "9090"
        prometheus.io/path: /metrics
    spec:
      securityContext:
        runAsNonRoot: true
        runAsUser: 10001
        runAsGroup: 10001
        fsGroup: 10001
      terminationGracePeriodSeconds: 30
      containers:
        - name: map
          image: radarplace:0.1
          imagePullPolicy: IfNotPresent
          args:
            - --services=map
            - --listen=0.0.0.0:50051
            - --allow-plaintext
            - --data-dir=/var/lib/radarplace
            - --embedding-target=dns:///radarplace-embedding.radarplace.svc.cluster.local:50051
            - --embedding-target-token=$(EMBEDDING_TOKEN)
            - --tokens-file=/etc/radarplace/tokens/tokens.txt
            - --metrics-address=0.0.0.0:9090
            - --localize-candidates=$(LOCALIZE_CANDIDATES)
            - --rank-by=$(RANK_BY)
            - --max-kl=$(MAX_KL)
            - --max-uncertainty=$(MAX_UNCERTAINTY)
            - --threads=$(GRPC_THREADS)
            - --grace-s=20
          envFrom:
            - configMapRef:
                name: radarplace-config
          env:
            - name: EMBEDDING_TOKEN
              valueFrom:
                secretKeyRef:
                  name: radarplace-tokens
                  key: embedding-token
          ports:
            - name: grpc
              containerPort: 50051
            - name: metrics
              containerPort: 9090
          # SERVING only once every route on the volume has loaded.
          startupProbe:
            grpc:
              port: 50051
            periodSeconds: 5
            failureThreshold: 120
          readinessProbe:
            grpc:
              port: 50051
              service: radarplace.v1.MapService
            periodSeconds: 5
            failureThreshold: 2
          livenessProbe:
            grpc:
              port: 50051
            periodSeconds: 20
            failureThreshold: 3
          resources:
            requests:
              cpu: "3"
              memory: 2Gi
            limits:
              cpu: "4"
              memory: 3Gi
          securityContext:
            allowPrivilegeEscalation: false
            readOnlyRootFilesystem: true
            capabilities:
              drop: ["ALL"]
          volumeMounts:
            - name: routes
              mountPath: /var/lib/radarplace
            - name: tokens
              mountPath: /etc/radarplace/tokens
              readOnly: true
      volumes:
        - name: tokens
          secret:
            secretName: radarplace-tokens
            items:
              - key: tokens.txt
                path: tokens.txt
  volumeClaimTemplates:
    - metadata:
        name: routes
        labels:
          app.kubernetes.io/name: radarplace-map
      spec:
        accessModes: ["ReadWriteOnce"]
        resources:
          requests:
            storage: 10Gi
---
apiVersion: policy/v1
kind: PodDisruptionBudget
metadata:
  name: radarplace-map
  namespace: radarplace
spec:
  # With two replicas per route, draining two shards at once could take both homes
  # of some route away.
  maxUnavailable: 1
  selector:
    matchLabels:
      app.kubernetes.io/name: radarplace-map
