#!/usr/bin/python3
"""A Python client against the radarplace gRPC contract.

Generates Python stubs from proto/radarplace/v1/*.proto into a temporary directory
(grpc_tools.protoc, or protoc + grpc_python_plugin), starts the fake-model server host,
then teaches a route and localizes against it from Python: proof that the wire contract
is language-neutral. Also checks health and server reflection with raw-bytes calls.

  /usr/bin/python3 test_python_client.py --server build/tests/server/server_test_host \
      --proto-dir proto
"""
import argparse
import glob
import os
import shutil
import subprocess
import sys
import tempfile
import unittest

import grpc
import numpy as np

ARGS = None
STUBS = {}
SERVER = {}

AZIMUTHS, BINS, RESOLUTION = 64, 200, 0.5


def generate_stubs(proto_dir, out_dir):
    protos = sorted(glob.glob(os.path.join(proto_dir, "radarplace", "v1", "*.proto")))
    try:
        import grpc_tools  # noqa: F401
        command = [sys.executable, "-m", "grpc_tools.protoc"]
        plugin = []
    except ImportError:
        command = ["protoc"]
        plugin = ["--plugin=protoc-gen-grpc_python=" + shutil.which("grpc_python_plugin")]
    subprocess.check_call(command + plugin + ["-I", proto_dir, "--python_out", out_dir,
                                              "--grpc_python_out", out_dir] + protos)
    sys.path.insert(0, out_dir)
    from radarplace.v1 import embedding_pb2, embedding_pb2_grpc, map_pb2, map_pb2_grpc, scan_pb2
    STUBS.update(scan=scan_pb2, embedding=embedding_pb2, embedding_grpc=embedding_pb2_grpc,
                 map=map_pb2, map_grpc=map_pb2_grpc)


def polar_scan(place, timestamp_us, noise=0):
    """A scan whose bright blobs are a deterministic function of `place`."""
    rng = np.random.default_rng(place)
    power = np.zeros((AZIMUTHS, BINS), dtype=np.uint8)
    for _ in range(12):
        a0, b0 = rng.integers(0, AZIMUTHS), rng.integers(10, BINS - 10)
        for da in range(-2, 3):
            power[(a0 + da) % AZIMUTHS, b0 - 6:b0 + 7] = 230
    if noise:
        speckle = np.random.default_rng(place + 1000).integers(0, noise + 1, power.shape)
        power = np.minimum(255, power.astype(np.int32) + speckle).astype(np.uint8)
    scan = STUBS["scan"].Scan()
    scan.polar.timestamp_us = timestamp_us
    scan.polar.num_azimuths = AZIMUTHS
    scan.polar.num_bins = BINS
    scan.polar.range_resolution_m = RESOLUTION
    scan.polar.power = power.tobytes()
    return scan


def place_time(i):
    return 1_600_000_000_000_000 + i * 1_000_000


def setUpModule():
    SERVER["stub_dir"] = tempfile.mkdtemp(prefix="radarplace-py-stubs-")
    generate_stubs(ARGS.proto_dir, SERVER["stub_dir"])
    SERVER["data_dir"] = tempfile.mkdtemp(prefix="radarplace-py-routes-")
    process = subprocess.Popen([ARGS.server, "--data-dir", SERVER["data_dir"]],
                               stdin=subprocess.PIPE, stdout=subprocess.PIPE, text=True)
    line = process.stdout.readline().split()
    if len(line) != 2 or line[0] != "PORT":
        process.kill()
        raise RuntimeError("server host did not report its port: %r" % line)
    SERVER["process"] = process
    channel = grpc.insecure_channel("127.0.0.1:" + line[1], options=[
        ("grpc.max_send_message_length", 16 << 20), ("grpc.max_receive_message_length", 16 << 20)])
    grpc.channel_ready_future(channel).result(timeout=10)
    SERVER["channel"] = channel


def tearDownModule():
    SERVER["channel"].close()
    process = SERVER["process"]
    process.stdin.close()  # the host shuts down gracefully when its stdin closes
    process.wait(timeout=20)
    shutil.rmtree(SERVER["stub_dir"], ignore_errors=True)
    shutil.rmtree(SERVER["data_dir"], ignore_errors=True)


class PythonClientTest(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        cls.map = STUBS["map_grpc"].MapServiceStub(SERVER["channel"])
        cls.embed = STUBS["embedding_grpc"].EmbeddingServiceStub(SERVER["channel"])
        m = STUBS["map"]

        def upload():
            yield m.UploadTeachRunRequest(header=m.TeachRunHeader(route_id="py-route", run_name="py-run"))
            for i in range(12):
                place = m.TeachPlace(pose=m.Pose(x_m=5.0 * i, y_m=1.0, yaw_rad=0.1))
                place.scan.CopyFrom(polar_scan(i, place_time(i)))
                yield m.UploadTeachRunRequest(place=place)

        cls.uploaded = cls.map.UploadTeachRun(upload(), timeout=30)

    def test_upload_made_the_route(self):
        self.assertEqual(self.uploaded.places_added, 12)
        self.assertEqual(self.uploaded.route.route_id, "py-route")
        routes = self.map.ListRoutes(STUBS["map"].ListRoutesRequest(), timeout=10).routes
        self.assertIn("py-route", [r.route_id for r in routes])

    def test_model_info(self):
        info = self.embed.GetModelInfo(STUBS["embedding"].GetModelInfoRequest(), timeout=10)
        self.assertEqual(info.width, 64)
        self.assertEqual(info.dim, 32)
        self.assertGreater(info.bins_needed_oxford, 0)

    def test_localize_unary(self):
        m = STUBS["map"]
        request = m.LocalizeRequest(route_id="py-route", top_k=3)
        request.scan.CopyFrom(polar_scan(7, place_time(7) + 100, noise=20))
        answer = self.map.LocalizeScan(request, timeout=10)
        self.assertEqual(len(answer.candidates), 3)
        best = answer.candidates[0]
        self.assertEqual(best.place_index, 7)
        self.assertEqual(best.run_name, "py-run")
        self.assertEqual(best.timestamp_us, place_time(7))
        self.assertAlmostEqual(best.pose.x_m, 35.0)
        self.assertLessEqual(best.kl_divergence, answer.candidates[1].kl_divergence)
        self.assertEqual(answer.query_timestamp_us, place_time(7) + 100)
        self.assertTrue(answer.accepted)

    def test_localize_stream_in_order(self):
        m = STUBS["map"]
        places = [2, 9, 0, 11]

        def requests():
            for p in places:
                r = m.LocalizeRequest(route_id="py-route", top_k=1)
                r.scan.CopyFrom(polar_scan(p, place_time(p), noise=10))
                yield r

        answers = list(self.map.LocalizeStream(requests(), timeout=20))
        self.assertEqual([a.sequence for a in answers], [0, 1, 2, 3])
        self.assertEqual([a.candidates[0].place_index for a in answers], places)

    def test_errors_carry_codes_and_fields(self):
        m = STUBS["map"]
        request = m.LocalizeRequest(route_id="no-such-route")
        request.scan.CopyFrom(polar_scan(1, 1))
        with self.assertRaises(grpc.RpcError) as caught:
            self.map.LocalizeScan(request, timeout=10)
        self.assertEqual(caught.exception.code(), grpc.StatusCode.NOT_FOUND)
        self.assertIn("route_id", caught.exception.details())
        bad = m.LocalizeRequest(route_id="py-route")
        bad.scan.CopyFrom(polar_scan(1, 1))
        bad.scan.polar.num_bins = 199
        with self.assertRaises(grpc.RpcError) as caught:
            self.map.LocalizeScan(bad, timeout=10)
        self.assertEqual(caught.exception.code(), grpc.StatusCode.INVALID_ARGUMENT)
        self.assertIn("power", caught.exception.details())

    def test_health_and_reflection(self):
        channel = SERVER["channel"]
        check = channel.unary_unary("/grpc.health.v1.Health/Check")
        service = b"radarplace.v1.MapService"
        # HealthCheckRequest{service}: field 1, length-delimited. Response status 1 = SERVING.
        self.assertEqual(check(b"\x0a" + bytes([len(service)]) + service, timeout=10), b"\x08\x01")
        reflect = channel.stream_stream("/grpc.reflection.v1alpha.ServerReflection/ServerReflectionInfo")
        # ServerReflectionRequest{list_services: ""} is field 7, empty string.
        replies = list(reflect(iter([b"\x3a\x00"]), timeout=10))
        self.assertEqual(len(replies), 1)
        for name in (b"radarplace.v1.MapService", b"radarplace.v1.EmbeddingService", b"grpc.health.v1.Health"):
            self.assertIn(name, replies[0])


def main():
    global ARGS
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--server", required=True, help="path of server_test_host")
    parser.add_argument("--proto-dir", required=True, help="the repository's proto/ folder")
    ARGS, rest = parser.parse_known_args()
    unittest.main(argv=[sys.argv[0]] + rest, verbosity=2)


if __name__ == "__main__":
    main()
