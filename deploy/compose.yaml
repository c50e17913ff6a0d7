# One host, the same topology as the cluster: one embedding server and two map shards.
#
#   cp deploy/tokens.example.txt deploy/tokens.txt   # and replace the tokens
#   mkdir -p deploy/models && cp -r out/demo/model/. deploy/models/
#   docker compose -f deploy/compose.yaml up --build
#   radarplace-client --target 127.0.0.1:50061,127.0.0.1:50062 --token <operator> routes list
#
# The shard list a client passes must name the shards exactly as here, in any order.
name: radarplace
services:
  embedding:
    build:
      context: ..
      dockerfile: Dockerfile
    image: radarplace:0.1
    command:
      - --services=embedding
      - --listen=0.0.0.0:50051
      - --allow-plaintext
      - --model-dir=/models
      - --tokens-file=/run/secrets/tokens
      - --metrics-address=0.0.0.0:9090
      - --max-batch=16
      - --max-queue-delay-us=4000
    volumes:
      - ./models:/models:ro
    secrets:
      - tokens
    ports:
      - "127.0.0.1:50051:50051"
    restart: unless-stopped

  map-0:
    image: radarplace:0.1
    command: &map-command
      - --services=map
      - --listen=0.0.0.0:50051
      - --allow-plaintext
      - --data-dir=/var/lib/radarplace
      - --embedding-target=embedding:50051
      - --embedding-target-token=${RADARPLACE_EMBEDDING_TOKEN:?set it to an operator token from tokens.txt}
      - --tokens-file=/run/secrets/tokens
      - --metrics-address=0.0.0.0:9090
    volumes:
      - routes-0:/var/lib/radarplace
    secrets:
      - tokens
    ports:
      - "127.0.0.1:50061:50051"
    depends_on:
      embedding:
        condition: service_healthy
    restart: unless-stopped

  map-1:
    image: radarplace:0.1
    command: *map-command
    volumes:
      - routes-1:/var/lib/radarplace
    secrets:
      - tokens
    ports:
      - "127.0.0.1:50062:50051"
    depends_on:
      embedding:
        condition: service_healthy
    restart: unless-stopped

secrets:
  tokens:
    file: ./tokens.txt

volumes:
  routes-0:
  routes-1:
