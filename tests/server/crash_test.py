#!/usr/bin/python3
"""Crash test: the real radarplace-server binary killed with SIGKILL at random points of
replacing and appending uploads, restarted each time.

Every kill lands somewhere in an upload: while places stream in, while the version is
written, or inside the commit window (RADARPLACE_TEST_COMMIT_DELAY_MS holds each commit
between its version folder being in place and CURRENT naming it). After each restart
the route must be exactly the version before the upload or the version after it (run
names, place count, and a localization that finds a known place of that version at KL
~0), an upload the server acknowledged must have survived, and no temporary folder may
be left. Prints the kill count and the outcomes.

  /usr/bin/python3 crash_test.py --server build/server/radarplace-server \
      --proto-dir proto --model-dir models/default [--kills 50] [--seed 1]
"""
import argparse
import glob
import os
import random
import shutil
import signal
import socket
import subprocess
import sys
import tempfile
import threading
import time

import grpc
import numpy as np

DIM = 256  # the shipped model's d (uploads must carry the served model's id)
MODEL_ID = None
PLACES_PER_RUN = 60


def generate_stubs(proto_dir, out_dir):
    protos = sorted(glob.glob(os.path.join(proto_dir, "radarplace", "v1", "*.proto")))
    subprocess.check_call([sys.executable, "-m", "grpc_tools.protoc", "-I", proto_dir,
                           "--python_out", out_dir, "--grpc_python_out", out_dir] + protos)
    sys.path.insert(0, out_dir)


def free_port():
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def family(run_seed, i):
    """Place i of a run: a unit-length mean (deterministic) with a small variance."""
    rng = np.random.default_rng(run_seed * 100003 + i)
    mean = rng.normal(size=DIM).astype(np.float32)
    mean /= np.linalg.norm(mean)
    return mean, np.full(DIM, 0.01, dtype=np.float32)


class Server:
    def __init__(self, binary, data_dir, log):
        self.binary, self.data_dir, self.log = binary, data_dir, log
        self.process = None

    def start(self, map_pb2_grpc):
        self.port = free_port()
        env = dict(os.environ, RADARPLACE_TEST_COMMIT_DELAY_MS="120")
        self.process = subprocess.Popen(
            [self.binary, "--services", "map", "--model-dir", MODEL_DIR, "--data-dir", self.data_dir,
             "--listen", "127.0.0.1:%d" % self.port], stdout=self.log, stderr=self.log, env=env)
        self.channel = grpc.insecure_channel("127.0.0.1:%d" % self.port)
        self.stub = map_pb2_grpc.MapServiceStub(self.channel)
        deadline = time.time() + 30
        while time.time() < deadline:
            if self.process.poll() is not None:
                raise RuntimeError("server exited with %d at start" % self.process.returncode)
            try:
                self.stub.ListRoutes(MAP.ListRoutesRequest(), timeout=1)
                return
            except grpc.RpcError:
                time.sleep(0.05)
        raise RuntimeError("server did not become ready")

    def kill(self):
        self.process.send_signal(signal.SIGKILL)
        self.process.wait()
        self.channel.close()


def upload_requests(route, run, run_seed, replace, pace_s):
    yield MAP.UploadTeachRunRequest(header=MAP.TeachRunHeader(route_id=route, run_name=run,
                                                              replace=replace))
    for i in range(PLACES_PER_RUN):
        mean, variance = family(run_seed, i)
        place = MAP.TeachPlace(pose=MAP.Pose(x_m=2.0 * i, y_m=0.0, yaw_rad=0.0))
        place.embedding.model_id = MODEL_ID
        place.embedding.samples = 8
        place.embedding.mean.extend(mean.tolist())
        place.embedding.variance.extend(variance.tolist())
        place.embedding.timestamp_us = 1_600_000_000_000_000 + run_seed * 10**9 + i * 250_000
        if pace_s:
            time.sleep(pace_s)
        yield MAP.UploadTeachRunRequest(place=place)


def describe(info):
    return (info.version, info.num_places, tuple(r.name for r in info.runs))


def expected_after(state, run, replace):
    """The route's (runs [(name, seed)]) after an upload of `run`."""
    return [run] if replace else state + [run]


def check_route(stub, runs, label):
    """Errors (strings) when the served route does not hold exactly `runs`."""
    errors = []
    try:
        info = stub.GetRoute(MAP.GetRouteRequest(route_id="r"), timeout=5)
    except grpc.RpcError as e:
        return ["%s: GetRoute failed: %s %s" % (label, e.code(), e.details())]
    if [r.name for r in info.runs] != [name for name, _ in runs]:
        errors.append("%s: runs %s, expected %s" % (label, [r.name for r in info.runs],
                                                    [n for n, _ in runs]))
    if info.num_places != PLACES_PER_RUN * len(runs):
        errors.append("%s: %d places, expected %d" % (label, info.num_places,
                                                      PLACES_PER_RUN * len(runs)))
    # A known place of the last run is found where that version has it.
    name, seed = runs[-1]
    k = 17
    mean, variance = family(seed, k)
    query = MAP.LocalizeRequest(route_id="r", top_k=1)
    query.embedding.model_id = MODEL_ID
    query.embedding.samples = 8
    query.embedding.mean.extend(mean.tolist())
    query.embedding.variance.extend(variance.tolist())
    answer = stub.LocalizeScan(query, timeout=5)
    want = PLACES_PER_RUN * (len(runs) - 1) + k
    if not answer.candidates or answer.candidates[0].place_index != want or \
            answer.candidates[0].kl_divergence > 1e-3:
        errors.append("%s: place %d of run %s not found at KL ~0 (%s)" % (
            label, k, name, answer.candidates[0] if answer.candidates else "no candidates"))
    return errors


def main():
    parser = argparse.ArgumentParser()
    parser.add_argument("--server", required=True)
    parser.add_argument("--proto-dir", required=True)
    parser.add_argument("--kills", type=int, default=50)
    parser.add_argument("--seed", type=int, default=1)
    parser.add_argument("--model-dir", required=True, help="the model the server loads")
    args = parser.parse_args()
    global MODEL_ID, DIM
    import json
    manifest = json.load(open(os.path.join(args.model_dir, "model.json")))
    MODEL_ID, DIM = manifest["model_id"], manifest["dim"]
    global MODEL_DIR
    MODEL_DIR = args.model_dir
    stub_dir = tempfile.mkdtemp(prefix="radarplace-crash-stubs-")
    data_dir = tempfile.mkdtemp(prefix="radarplace-crash-data-")
    generate_stubs(args.proto_dir, stub_dir)
    global MAP
    from radarplace.v1 import map_pb2 as MAP, map_pb2_grpc
    rng = random.Random(args.seed)
    log = open(os.path.join(data_dir, "server.log"), "w")
    server = Server(args.server, data_dir, log)
    server.start(map_pb2_grpc)
    runs = [("run-0", 1000)]
    server.stub.UploadTeachRun(upload_requests("r", "run-0", 1000, False, 0), timeout=30)
    errors = check_route(server.stub, runs, "initial")
    outcomes = {"old": 0, "new": 0}
    for kill in range(args.kills):
        replace = rng.random() < 0.4
        run = ("run-%d" % (kill + 1), 2000 + kill)
        pace = rng.choice([0.0, 0.0005, 0.002])
        acknowledged = threading.Event()

        def do_upload():
            try:
                server.stub.UploadTeachRun(upload_requests("r", run[0], run[1], replace, pace),
                                           timeout=30)
                acknowledged.set()
            except grpc.RpcError:
                pass

        worker = threading.Thread(target=do_upload)
        worker.start()
        time.sleep(rng.uniform(0.0, 0.35))
        server.kill()
        worker.join()
        server.start(map_pb2_grpc)
        new = expected_after(runs, run, replace)
        old_errors = check_route(server.stub, runs, "kill %d (old)" % kill)
        new_errors = check_route(server.stub, new, "kill %d (new)" % kill)
        leftovers = [p for p in os.listdir(os.path.join(data_dir, "routes", "r"))
                     if p.startswith(".tmp-")]
        if leftovers:
            errors.append("kill %d: leftovers %s" % (kill, leftovers))
        if not new_errors:
            outcomes["new"] += 1
            runs = new
        elif not old_errors and not acknowledged.is_set():
            outcomes["old"] += 1
        else:
            errors += (old_errors if acknowledged.is_set() else old_errors + new_errors) or \
                ["kill %d: an acknowledged upload was lost" % kill]
            break
    server.process.send_signal(signal.SIGTERM)
    server.process.wait()
    print("crash test: %d kills, route answered as the old version %d times and as the new "
          "version %d times, %d errors" % (args.kills, outcomes["old"], outcomes["new"],
                                            len(errors)))
    for e in errors:
        print("  " + e)
    shutil.rmtree(stub_dir, ignore_errors=True)
    if errors:
        print("data kept in", data_dir)
        return 1
    shutil.rmtree(data_dir, ignore_errors=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
