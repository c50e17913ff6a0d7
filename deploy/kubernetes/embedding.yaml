# EmbeddingService: stateless replicas (scans in, MC-dropout families out) behind a
# headless Service. gRPC keeps one HTTP/2 connection per target, so a ClusterIP would
# pin a client's every call to one pod; the headless Service gives the clients (map
# shards, vehicles) every pod's address and they balance per call (round_robin over
# dns:///radarplace-embedding...). The HPA adds replicas on CPU.
apiVersion: v1
kind: Service
metadata:
  name: radarplace-embedding
  namespace: radarplace
  labels:
    app.kubernetes.io/name: radarplace-embedding
    app.kubernetes.io/part-of: radarplace
spec:
  clusterIP: None
  selector:
    app.kubernetes.io/name: radarplace-embedding
  ports:
    - name: grpc
      port: 50051
      targetPort: grpc
    - name: metrics
      port: 9090
      targetPort: metrics
---
apiVersion: apps/v1
kind: Deployment
metadata:
  name: radarplace-embedding
  namespace: radarplace
  labels:
    app.kubernetes.io/name: radarplace-embedding
    app.kubernetes.io/part-of: radarplace
spec:
  replicas: 8
  selector:
    matchLabels:
      app.kubernetes.io/name: radarplace-embedding
  strategy:
    rollingUpdate:
      maxUnavailable: 0
      maxSurge: 1
  template:
    metadata:
      labels:
        app.kubernetes.io/name: radarplace-embedding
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
        - name: embedding
          image: radarplace:0.1
          imagePullPolicy: IfNotPresent
          args:
            - --services=embedding
            - --listen=0.0.0.0:50051
            - --allow-plaintext
            - --model-dir=/models
            - --tokens-file=/etc/radarplace/tokens/tokens.txt
            - --metrics-address=0.0.0.0:9090
            - --torch-threads=$(TORCH_THREADS)
            - --max-batch=$(MAX_BATCH)
            - --max-queue-delay-us=$(MAX_QUEUE_DELAY_US)
            - --max-queue=$(MAX_QUEUE)
            - --embed-workers=$(EMBED_WORKERS)
            - --threads=$(GRPC_THREADS)
            - --grace-s=20
          envFrom:
            - configMapRef:
                name: radarplace-config
          ports:
            - name: grpc
              containerPort: 50051
            - name: metrics
              containerPort: 9090
          # grpc.health.v1: SERVING once the model has loaded.
          startupProbe:
            grpc:
              port: 50051
            periodSeconds: 5
            failureThreshold: 60
          readinessProbe:
            grpc:
              port: 50051
              service: radarplace.v1.EmbeddingService
            periodSeconds: 5
            failureThreshold: 2
          livenessProbe:
            grpc:
              port: 50051
            periodSeconds: 20
            failureThreshold: 3
          resources:
            requests:
              cpu: "4"
              memory: 1Gi
            limits:
              cpu: "4"
              memory: 2Gi
          securityContext:
            allowPrivilegeEscalation: false
            readOnlyRootFilesystem: true
            capabilities:
              drop: ["ALL"]
          volumeMounts:
            - name: models
              mountPath: /models
              readOnly: true
            - name: tokens
              mountPath: /etc/radarplace/tokens
              readOnly: true
      volumes:
        - name: models
          persistentVolumeClaim:
            claimName: radarplace-models
            readOnly: true
        - name: tokens
          secret:
            secretName: radarplace-tokens
            items:
              - key: tokens.txt
                path: tokens.txt
---
apiVersion: autoscaling/v2
kind: HorizontalPodAutoscaler
metadata:
  name: radarplace-embedding
  namespace: radarplace
  labels:
    app.kubernetes.io/part-of: radarplace
spec:
  scaleTargetRef:
    apiVersion: apps/v1
    kind: Deployment
    name: radarplace-embedding
  minReplicas: 8
  maxReplicas: 24
  metrics:
    - type: Resource
      resource:
        name: cpu
        target:
          type: Utilization
          averageUtilization: 70
  behavior:
    scaleDown:
      stabilizationWindowSeconds: 300
---
apiVersion: policy/v1
kind: PodDisruptionBudget
metadata:
  name: radarplace-embedding
  namespace: radarplace
spec:
  maxUnavailable: 1
  selector:
    matchLabels:
      app.kubernetes.io/name: radarplace-embedding
