#!/usr/bin/env python3
"""Checks the Dockerfile, the Kubernetes manifests and the compose file without a
Docker engine or a cluster: the runtime image installs exactly the Debian packages
whose shared libraries the built binaries load, the builder installs exactly
scripts/install-deps, and every server flag the manifests pass exists.

  deploy_test.py SOURCE_DIR [SERVER_BINARY PROBE_BINARY]
"""
import json
import os
import re
import shlex
import subprocess
import sys
import unittest

import yaml

SOURCE = sys.argv[1] if len(sys.argv) > 1 else os.path.join(os.path.dirname(__file__), "..", "..")
SERVER = sys.argv[2] if len(sys.argv) > 2 else ""
PROBE = sys.argv[3] if len(sys.argv) > 3 else ""
# Present in debian:12-slim (apt itself needs them), so the runtime stage need not name them.
BASE_IMAGE_PACKAGES = {"libc6", "libstdc++6", "libgcc-s1"}


def read(path):
    with open(os.path.join(SOURCE, path)) as f:
        return f.read()


def dockerfile_stages():
    """[(from_line, [instructions])] with line continuations joined."""
    text = re.sub(r"\\\n", " ", read("Dockerfile"))
    stages = []
    for line in text.splitlines():
        line = line.strip()
        if not line or line.startswith("#"):
            continue
        if line.upper().startswith("FROM "):
            stages.append((line, []))
        elif stages:
            stages[-1][1].append(line)
    return stages


def apt_installs(instructions):
    """Packages named after 'apt-get install' in RUN instructions."""
    packages = []
    for ins in instructions:
        if not ins.upper().startswith("RUN "):
            continue
        for command in re.split(r"&&|;", ins[4:]):
            words = shlex.split(command)
            if "apt-get" in words and "install" in words:
                packages += [w for w in words[words.index("install") + 1:] if not w.startswith("-")]
    return packages


def install_deps_packages():
    text = read("scripts/install-deps")
    body = re.search(r"PACKAGES=\((.*?)\n\)", text, re.S).group(1)
    lines = [l.split("#", 1)[0] for l in body.splitlines()]
    return " ".join(lines).split()


_INSTALLED = None


def installed_packages():
    """{package: [dependency clauses]} for every installed package, from one dpkg-query."""
    global _INSTALLED
    if _INSTALLED is None:
        out = subprocess.run(
            ["dpkg-query", "-W", "-f=${db:Status-Abbrev}\t${Package}\t${Depends}, ${Pre-Depends}\n"],
            capture_output=True, text=True, check=True).stdout
        _INSTALLED = {}
        for line in out.splitlines():
            status, package, depends = (line.split("\t") + ["", ""])[:3]
            if status.startswith("ii"):
                _INSTALLED[package] = [c for c in depends.split(",") if c.strip()]
    return _INSTALLED


def installed(package):
    return package in installed_packages()


def depends_closure(roots):
    """Installed packages reachable from roots through Depends/Pre-Depends (for an
    alternative "a | b", the first one installed)."""
    packages = installed_packages()
    seen, todo = set(), list(roots)
    while todo:
        p = todo.pop()
        if p in seen or p not in packages:
            continue
        seen.add(p)
        for clause in packages[p]:
            for alternative in clause.split("|"):
                name = alternative.strip().split(" ")[0].split(":")[0]
                if name in packages:
                    todo.append(name)
                    break
    return seen


def needed_packages(binary):
    """Debian packages providing the binary's DT_NEEDED libraries: {package: [libs]}."""
    dump = subprocess.run(["objdump", "-p", binary], capture_output=True, text=True, check=True).stdout
    libraries = re.findall(r"NEEDED\s+(\S+)", dump)
    cache = subprocess.run(["ldconfig", "-p"], capture_output=True, text=True).stdout
    paths = {}  # lib -> [resolved path, linker-cache path]
    for lib in libraries:
        match = re.search(r"^\s*" + re.escape(lib) + r" \(.*x86-64.*\) => (\S+)$", cache, re.M) or \
                re.search(r"^\s*" + re.escape(lib) + r" .*=> (\S+)$", cache, re.M)
        if not match:
            raise AssertionError(f"{binary}: {lib} is not in the linker cache")
        # Alternatives (libblas.so.3) are symlinks into the providing package.
        paths[lib] = [os.path.realpath(match.group(1)), match.group(1)]
    # One dpkg -S for every path: each call reads the whole package database.
    everything = sorted({p for ps in paths.values() for p in ps})
    out = subprocess.run(["dpkg", "-S"] + everything, capture_output=True, text=True).stdout
    owner_of = {}
    for line in out.splitlines():
        if ": " in line and not line.startswith("diversion"):
            package, path = line.split(": ", 1)
            for one in package.split(", "):
                owner_of.setdefault(path.strip(), one.split(":")[0])
    packages = {}
    for lib, candidates in paths.items():
        owner = next((owner_of[c] for c in candidates if c in owner_of), None)
        if owner is None:
            raise AssertionError(f"{binary}: no Debian package owns {candidates[0]} ({lib})")
        packages.setdefault(owner, []).append(lib)
    return packages


class DockerfileTest(unittest.TestCase):
    def setUp(self):
        self.stages = dockerfile_stages()
        self.assertEqual(len(self.stages), 2, "expected a builder and a runtime stage")
        self.builder, self.runtime = self.stages

    def test_both_stages_are_debian_12(self):
        self.assertRegex(self.builder[0], r"^FROM debian:12(\s|$)")
        self.assertRegex(self.builder[0], r"AS builder$")
        self.assertRegex(self.runtime[0], r"^FROM debian:12-slim AS runtime$")

    def test_builder_installs_exactly_install_deps(self):
        runs = " ".join(i for i in self.builder[1] if i.upper().startswith("RUN "))
        self.assertIn("bash /src/scripts/install-deps", runs)
        self.assertTrue(any(i.startswith("COPY scripts/install-deps") for i in self.builder[1]))
        self.assertEqual(apt_installs(self.builder[1]), [],
                         "the builder must install through scripts/install-deps only")

    def test_install_deps_packages_are_installed_here(self):
        missing = [p for p in install_deps_packages() if not installed(p)]
        self.assertEqual(missing, [], "scripts/install-deps names packages this Debian 12 lacks")

    def test_runtime_packages_are_runtime_libraries_of_install_deps(self):
        runtime = apt_installs(self.runtime[1])
        self.assertTrue(runtime)
        for p in runtime:
            self.assertTrue(installed(p), f"{p}: not a package of this Debian 12 machine")
            self.assertFalse(p.endswith("-dev"), f"{p}: -dev packages belong in the builder")
        closure = depends_closure(install_deps_packages())
        outside = sorted(set(runtime) - closure)
        self.assertEqual(outside, [], "runtime packages not pulled in by scripts/install-deps")

    @unittest.skipUnless(SERVER and os.path.exists(SERVER) and PROBE and os.path.exists(PROBE),
                         "binaries not built")
    def test_runtime_packages_are_exactly_what_the_binaries_load(self):
        needed = {}
        for binary in (SERVER, PROBE):
            for package, libs in needed_packages(binary).items():
                needed.setdefault(package, set()).update(libs)
        want = set(needed) - BASE_IMAGE_PACKAGES
        have = set(apt_installs(self.runtime[1]))
        self.assertEqual(sorted(want - have), [],
                         "libraries the binaries load but the runtime lacks: " +
                         ", ".join(f"{p} ({', '.join(sorted(needed[p]))})" for p in sorted(want - have)))
        self.assertEqual(sorted(have - want), [], "runtime packages nothing loads")

    def test_runtime_user_entrypoint_and_healthcheck(self):
        ins = self.runtime[1]
        user = [i for i in ins if i.upper().startswith("USER ")]
        self.assertEqual(len(user), 1)
        self.assertNotIn(user[0].split()[1].split(":")[0], ("root", "0"))
        self.assertIn('ENTRYPOINT ["radarplace-server"]', ins)
        health = [i for i in ins if i.upper().startswith("HEALTHCHECK ")]
        self.assertEqual(len(health), 1)
        self.assertIn("radarplace-health-probe", health[0])
        copies = [i for i in ins if i.startswith("COPY --from=builder")]
        self.assertTrue(copies)
        builder_runs = " ".join(self.builder[1])
        for tool in ("radarplace-server", "radarplace-health-probe"):
            self.assertIn(f"/out/bin/{tool}", builder_runs)

    def test_runtime_copies_every_file_the_shipped_model_loads(self):
        # The shipped model is a composite: its model.json names member folders, each
        # with a model.json and the weights file that one names.
        copied = set()
        for ins in self.runtime[1]:
            words = ins.split()
            if words[0] != "COPY" or words[1].startswith("--"):
                continue
            *sources, dest = words[1:]
            for source in sources:
                self.assertTrue(os.path.exists(os.path.join(SOURCE, source)), source)
                if source.startswith("models/default/"):
                    # A file copied to a folder (DEST ending in /) keeps its name there.
                    self.assertTrue(dest.endswith("/"), ins)
                    copied.add(os.path.join(dest, os.path.basename(source)))
        manifest = json.loads(read("models/default/model.json"))
        needed = ["/models/model.json"]
        for member in manifest.get("members", []):
            member_manifest = json.loads(read(f"models/default/{member}/model.json"))
            network = member_manifest.get("weights") or member_manifest["torchscript"]
            needed += [f"/models/{member}/model.json", f"/models/{member}/{network}"]
        if not manifest.get("members"):
            needed.append(f"/models/{manifest['weights']}")
        for path in needed:
            self.assertIn(path, copied)


_FLAGS = []


def server_flags():
    """The flags `radarplace-server --help` lists; None without the binary."""
    if not (SERVER and os.path.exists(SERVER)):
        return None
    if not _FLAGS:
        usage = subprocess.run([SERVER, "--help"], capture_output=True, text=True).stdout
        _FLAGS.append(set(re.findall(r"^\s+--([a-z0-9-]+)", usage, re.M)))
        assert "listen" in _FLAGS[0], "radarplace-server --help lists no --listen"
    return _FLAGS[0]


def check_args(test, args, env_names, where):
    flags = server_flags()
    for arg in args:
        test.assertTrue(arg.startswith("--"), f"{where}: {arg!r} is not a flag")
        name = arg[2:].split("=", 1)[0]
        if flags is not None:
            test.assertIn(name, flags, f"{where}: radarplace-server has no --{name}")
        for var in re.findall(r"\$\(([A-Z_]+)\)", arg):
            test.assertIn(var, env_names, f"{where}: $({var}) is not defined")


class KubernetesTest(unittest.TestCase):
    def setUp(self):
        root = os.path.join(SOURCE, "deploy", "kubernetes")
        with open(os.path.join(root, "kustomization.yaml")) as f:
            kustomization = yaml.safe_load(f)
        self.docs = []
        for name in kustomization["resources"]:
            with open(os.path.join(root, name)) as f:
                self.docs += [d for d in yaml.safe_load_all(f) if d]
        self.by_kind = {}
        for d in self.docs:
            self.by_kind.setdefault(d["kind"], {})[d["metadata"]["name"]] = d
        self.config = self.by_kind["ConfigMap"]["radarplace-config"]["data"]

    def env_names(self, container):
        names = set()
        for source in container.get("envFrom", []):
            self.assertEqual(source["configMapRef"]["name"], "radarplace-config")
            names |= set(self.config)
        for e in container.get("env", []):
            names.add(e["name"])
            ref = e.get("valueFrom", {}).get("secretKeyRef")
            if ref:
                secret = self.by_kind["Secret"][ref["name"]]
                self.assertIn(ref["key"], secret["stringData"])
        return names

    def check_pod(self, pod, service):
        annotations = pod["metadata"]["annotations"]
        self.assertEqual(annotations["prometheus.io/scrape"], "true")
        (container,) = pod["spec"]["containers"]
        ports = {p["name"]: p["containerPort"] for p in container["ports"]}
        self.assertEqual(str(ports["metrics"]), annotations["prometheus.io/port"])
        self.assertIn(f"--metrics-address=0.0.0.0:{ports['metrics']}", container["args"])
        self.assertEqual(container["readinessProbe"]["grpc"]["port"], ports["grpc"])
        self.assertEqual(container["readinessProbe"]["grpc"]["service"], service)
        self.assertIn("grpc", container["livenessProbe"])
        self.assertTrue(pod["spec"]["securityContext"]["runAsNonRoot"])
        self.assertIn("--tokens-file=/etc/radarplace/tokens/tokens.txt", container["args"])
        secret_volumes = [v for v in pod["spec"]["volumes"] if "secret" in v]
        self.assertEqual(secret_volumes[0]["secret"]["secretName"], "radarplace-tokens")
        check_args(self, container["args"], self.env_names(container), pod["metadata"]["labels"]["app.kubernetes.io/name"])
        return container

    def test_embedding_is_a_deployment_behind_a_headless_service_with_cpu_hpa(self):
        deployment = self.by_kind["Deployment"]["radarplace-embedding"]
        service = self.by_kind["Service"]["radarplace-embedding"]
        self.assertEqual(service["spec"]["clusterIP"], "None")
        self.assertEqual(service["spec"]["selector"], deployment["spec"]["selector"]["matchLabels"])
        container = self.check_pod(deployment["spec"]["template"], "radarplace.v1.EmbeddingService")
        self.assertIn("--services=embedding", container["args"])
        self.assertEqual(container["resources"]["requests"]["cpu"], container["resources"]["limits"]["cpu"])
        self.assertEqual(container["resources"]["limits"]["cpu"], self.config["TORCH_THREADS"])
        hpa = self.by_kind["HorizontalPodAutoscaler"]["radarplace-embedding"]
        self.assertEqual(hpa["spec"]["scaleTargetRef"]["name"], "radarplace-embedding")
        (metric,) = hpa["spec"]["metrics"]
        self.assertEqual(metric["resource"]["name"], "cpu")
        self.assertLessEqual(hpa["spec"]["minReplicas"], hpa["spec"]["maxReplicas"])

    def test_map_shards_are_a_statefulset_with_a_volume_each(self):
        sts = self.by_kind["StatefulSet"]["radarplace-map"]
        service = self.by_kind["Service"][sts["spec"]["serviceName"]]
        self.assertEqual(service["spec"]["clusterIP"], "None")
        container = self.check_pod(sts["spec"]["template"], "radarplace.v1.MapService")
        self.assertIn("--services=map", container["args"])
        (claim,) = sts["spec"]["volumeClaimTemplates"]
        mounts = {m["name"]: m["mountPath"] for m in container["volumeMounts"]}
        self.assertEqual(mounts[claim["metadata"]["name"]], "/var/lib/radarplace")
        self.assertIn("--data-dir=/var/lib/radarplace", container["args"])
        target = [a for a in container["args"] if a.startswith("--embedding-target=")][0]
        self.assertIn("dns:///radarplace-embedding.radarplace.svc.cluster.local:50051", target)
        # The client's shard list names every StatefulSet pod, in order.
        shards = self.config["MAP_SHARDS"].split(",")
        self.assertEqual(len(shards), sts["spec"]["replicas"])
        for i, shard in enumerate(shards):
            self.assertEqual(shard, f"radarplace-map-{i}.radarplace-map.radarplace.svc.cluster.local:50051")


class ComposeTest(unittest.TestCase):
    def test_compose_services_and_flags(self):
        compose = yaml.safe_load(read("deploy/compose.yaml"))
        services = compose["services"]
        self.assertIn("--services=embedding", services["embedding"]["command"])
        maps = [n for n in services if n.startswith("map-")]
        self.assertGreaterEqual(len(maps), 2)
        volumes = set()
        for name in ["embedding"] + maps:
            command = services[name]["command"]
            check_args(self, [re.sub(r"\$\{[^}]*\}", "X", a) for a in command], set(), name)
            self.assertIn("--tokens-file=/run/secrets/tokens", command)
            if name.startswith("map-"):
                self.assertIn("--embedding-target=embedding:50051", command)
                volumes.add(services[name]["volumes"][0].split(":")[0])
        self.assertEqual(len(volumes), len(maps), "each shard needs its own volume")


if __name__ == "__main__":
    unittest.main(argv=[sys.argv[0], "-v"])
