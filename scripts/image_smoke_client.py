#!/usr/bin/python3
"""The client half of scripts/build-image's smoke run: from outside the image, ask the
server in it for its model, upload a short synthetic teach run and localize one of its
scans with LocalizeScan. Needs only Debian's python3-grpcio, python3-grpc-tools and
python3-numpy (scripts/install-deps), so it runs before anything is built on the host.

  image_smoke_client.py --target HOST:PORT --proto-dir proto

Prints one line per call; exits 1 when a call fails or the scan is not found among the
best three candidates.
"""
import argparse
import glob
import os
import subprocess
import sys
import tempfile

import grpc
import numpy as np

OXFORD_BIN_M = 0.0432
AZIMUTHS = 400
PLACES = 8


def stubs(proto_dir, out_dir):
    protos = sorted(glob.glob(os.path.join(proto_dir, "radarplace", "v1", "*.proto")))
    subprocess.check_call([sys.executable, "-m", "grpc_tools.protoc", "-I", proto_dir,
                           "--python_out", out_dir, "--grpc_python_out", out_dir] + protos)
    sys.path.insert(0, out_dir)
    from radarplace.v1 import embedding_pb2, embedding_pb2_grpc, map_pb2, map_pb2_grpc, scan_pb2
    return embedding_pb2, embedding_pb2_grpc, map_pb2, map_pb2_grpc, scan_pb2


def polar_scan(scan_pb2, place, bins):
    """A sweep whose bright returns are a fixed function of `place`: distinct places
    look distinct to any network, trained or not."""
    rng = np.random.default_rng(place)
    power = rng.integers(0, 40, (AZIMUTHS, bins), dtype=np.uint8)
    for _ in range(40):
        a, b = rng.integers(0, AZIMUTHS), rng.integers(20, bins - 20)
        power[max(0, a - 4):a + 4, b - 15:b + 15] = 240
    scan = scan_pb2.Scan()
    scan.polar.timestamp_us = 1_700_000_000_000_000 + place * 250_000
    scan.polar.num_azimuths = AZIMUTHS
    scan.polar.num_bins = bins
    scan.polar.range_resolution_m = OXFORD_BIN_M
    scan.polar.power = power.tobytes()
    return scan


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--target", required=True)
    parser.add_argument("--proto-dir", required=True)
    parser.add_argument("--route", default="image-smoke")
    args = parser.parse_args()
    with tempfile.TemporaryDirectory(prefix="radarplace-smoke-stubs-") as out:
        embedding_pb2, embedding_grpc, map_pb2, map_grpc, scan_pb2 = stubs(args.proto_dir, out)
        channel = grpc.insecure_channel(args.target)
        embedding = embedding_grpc.EmbeddingServiceStub(channel)
        maps = map_grpc.MapServiceStub(channel)

        info = embedding.GetModelInfo(embedding_pb2.GetModelInfoRequest(), timeout=30)
        print(f"GetModelInfo: {info.model_id} ({info.backbone}, W={info.width}, d={info.dim})")
        bins = max(info.bins_needed_oxford, 64)

        def upload():
            yield map_pb2.UploadTeachRunRequest(header=map_pb2.TeachRunHeader(
                route_id=args.route, run_name="smoke", replace=True))
            for i in range(PLACES):
                place = map_pb2.TeachPlace(pose=map_pb2.Pose(x_m=10.0 * i, y_m=0.0, yaw_rad=0.0),
                                           scan=polar_scan(scan_pb2, i, bins))
                yield map_pb2.UploadTeachRunRequest(place=place)

        uploaded = maps.UploadTeachRun(upload(), timeout=300)
        print(f"UploadTeachRun: route {uploaded.route.route_id}, {uploaded.places_added} places")

        wanted = 5
        answer = maps.LocalizeScan(map_pb2.LocalizeRequest(
            route_id=args.route, scan=polar_scan(scan_pb2, wanted, bins), top_k=3), timeout=60)
        found = [c.place_index for c in answer.candidates]
        print(f"LocalizeScan: scan of place {wanted} -> candidates {found}, "
              f"best kl {answer.candidates[0].kl_divergence:.4g}" if found else "LocalizeScan: no candidates")
        if wanted not in found:
            print(f"image_smoke_client: place {wanted} is not among the best three", file=sys.stderr)
            return 1
    return 0


if __name__ == "__main__":
    sys.exit(main())
