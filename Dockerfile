# syntax=docker/dockerfile:1
# radarplace-server image, two stages on Debian 12:
#   builder  the -dev packages (exactly scripts/install-deps) and a Release build;
#   runtime  only the shared libraries the binaries load, a non-root user, and a
#            gRPC health check.
# tests/deploy/dockerfile_test.py keeps the runtime package list equal to what the
# built binaries actually load (objdump NEEDED → Debian package), so the two stages
# cannot drift apart.
#
#   docker build -t radarplace:0.1 .
#   docker run -p 50051:50051 [-v $PWD/my-model:/models:ro] \
#       -v $PWD/tokens.txt:/etc/radarplace/tokens.txt:ro radarplace:0.1

FROM debian:12 AS builder
ENV DEBIAN_FRONTEND=noninteractive
COPY scripts/install-deps /src/scripts/install-deps
RUN apt-get update -q && bash /src/scripts/install-deps && rm -rf /var/lib/apt/lists/*
COPY . /src
RUN cmake -S /src -B /build -DCMAKE_BUILD_TYPE=Release \
          -DRADARPLACE_BUILD_TESTS=OFF -DRADARPLACE_BUILD_BENCH=OFF \
 && cmake --build /build -j"$(nproc)" \
          --target radarplace-server radarplace-health-probe \
 && install -D -m 0755 /build/server/radarplace-server /out/bin/radarplace-server \
 && install -D -m 0755 /build/client/radarplace-health-probe /out/bin/radarplace-health-probe

FROM debian:12-slim AS runtime
ENV DEBIAN_FRONTEND=noninteractive
# One package per shared library the two binaries load (libc6, libstdc++6 and
# libgcc-s1 are in the base image). libopenblas0-pthread provides libblas.so.3 and
# liblapack.so.3 (without it libtorch falls back to a BLAS ~20x slower). OpenCV's core
# and imgproc serve the map service's radar odometry (phase correlation of scans).
RUN apt-get update -q \
 && apt-get install -y -q --no-install-recommends \
      libtorch1.13 \
      libopenblas0-pthread \
      libgomp1 \
      libgrpc++1.51 \
      libgrpc29 \
      libprotobuf32 \
      libabsl20220623 \
      libspdlog1.10 \
      libfmt9 \
      libprometheus-cpp-core1.0 \
      libopencv-core406 \
      libopencv-imgproc406 \
 && rm -rf /var/lib/apt/lists/*
RUN groupadd --system --gid 10001 radarplace \
 && useradd --system --uid 10001 --gid radarplace --home-dir /var/lib/radarplace \
            --shell /usr/sbin/nologin radarplace \
 && install -d -o radarplace -g radarplace -m 0750 /var/lib/radarplace \
 && install -d -m 0755 /etc/radarplace /models
COPY --from=builder /out/bin/ /usr/local/bin/
# The shipped default model (models/default/MODEL_CARD.md): a composite whose two
# networks sit in its member folders; mount another model over /models. Routes keep
# the id of the model that taught them: routes taught with another model are refused
# (named) until taught again.
COPY models/default/model.json /models/
COPY models/default/member-1/model.json models/default/member-1/weights.pt /models/member-1/
COPY models/default/member-2/model.json models/default/member-2/weights.pt /models/member-2/
USER radarplace:radarplace
WORKDIR /var/lib/radarplace
VOLUME ["/var/lib/radarplace"]
# 50051 gRPC, 9090 Prometheus /metrics.
EXPOSE 50051 9090
# SERVING only once the model and the routes have loaded (server/server.h).
HEALTHCHECK --interval=10s --timeout=5s --start-period=60s --retries=3 \
  CMD ["radarplace-health-probe", "--target", "127.0.0.1:50051", "--timeout", "3"]
# Plaintext gRPC on a non-loopback address needs a tokens file (the server refuses
# otherwise); mount it from a secret. Override the flags to run one service only.
ENTRYPOINT ["radarplace-server"]
CMD ["--listen", "0.0.0.0:50051", "--model-dir", "/models", "--data-dir", "/var/lib/radarplace", \
     "--tokens-file", "/etc/radarplace/tokens.txt", "--metrics-address", "0.0.0.0:9090"]
