#!/usr/bin/env python3
"""The operators' dashboard and alerts against the real server: every metric, label and
label value that deploy/kubernetes/monitoring uses is one radarplace-server exports on
/metrics (started here on loopback with the tiny fixture model, after a teach run and a
few localizations), every expression is valid PromQL (promtool check rules), and each
alert fires when it should (promtool test rules on tests/deploy/alerts_test.yaml).

  monitoring_test.py SOURCE_DIR BUILD_DIR SERVER CLIENT PROBE
"""
import json
import os
import re
import shutil
import socket
import subprocess
import sys
import tempfile
import time
import unittest
import urllib.request

import yaml

SOURCE, BUILD, SERVER, CLIENT, PROBE = sys.argv[1:6]
MONITORING = os.path.join(SOURCE, "deploy", "kubernetes", "monitoring")
DASHBOARD = os.path.join(MONITORING, "radarplace-dashboard.json")
ALERTS = os.path.join(MONITORING, "radarplace-alerts.yaml")
# Labels Prometheus attaches when it scrapes, so /metrics does not carry them.
TARGET_LABELS = {"instance", "job"}
PROMQL_WORDS = {"by", "without", "on", "ignoring", "group_left", "group_right", "bool",
                "and", "or", "unless", "offset", "inf", "nan"}


def free_port():
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def run(args, **kwargs):
    return subprocess.run(args, capture_output=True, text=True, **kwargs)


class Scrape:
    """One /metrics page: {sample name: {label: set(values)}} and {sample: [values]}."""

    def __init__(self, text):
        self.text = text
        self.labels = {}
        self.values = {}
        for line in text.splitlines():
            if not line or line.startswith("#"):
                continue
            m = re.match(r"([a-zA-Z_:][\w:]*)(\{(.*)\})? (\S+)$", line)
            assert m, f"unparsable /metrics line: {line!r}"
            labels = dict(re.findall(r'(\w+)="((?:[^"\\]|\\.)*)"', m.group(3) or ""))
            entry = self.labels.setdefault(m.group(1), {})
            for k, v in labels.items():
                entry.setdefault(k, set()).add(v)
            self.values.setdefault(m.group(1), []).append((labels, float(m.group(4))))

    def value(self, name, **labels):
        return sum(v for l, v in self.values.get(name, []) if all(l.get(k) == x for k, x in labels.items()))


def expressions():
    """(where, PromQL) for every dashboard target and alert rule."""
    with open(DASHBOARD) as f:
        dashboard = json.load(f)
    out = []
    for panel in dashboard["panels"]:
        for target in panel.get("targets", []):
            out.append((f"dashboard panel {panel['title']!r} {target['refId']}", target["expr"]))
    with open(ALERTS) as f:
        for group in yaml.safe_load(f)["groups"]:
            for rule in group["rules"]:
                out.append((f"alert {rule['alert']}", rule["expr"]))
    return out


def dashboard_as_promql(expr):
    """Grafana's variables replaced by what they stand for, so promtool can parse it."""
    return expr.replace("$__rate_interval", "5m").replace("$instance", ".*")


def selectors(expr):
    """[(metric, [(label, op, value)])] for every series selector in a PromQL expression."""
    found = []
    for m in re.finditer(r'([a-zA-Z_:][\w:]*)\s*\{([^}]*)\}', expr):
        matchers = re.findall(r'(\w+)\s*(=~|!~|!=|=)\s*"([^"]*)"', m.group(2))
        found.append((m.group(1), matchers))
    # Bare metric names: identifiers that are neither functions, keywords, label lists
    # (by/without/on/ignoring (...)) nor inside strings or a selector's braces.
    bare = re.sub(r'"[^"]*"', '""', expr)
    bare = re.sub(r'\{[^}]*\}', "{}", bare)
    bare = re.sub(r'\b(by|without|on|ignoring|group_left|group_right)\s*\([^)]*\)', " ", bare)
    bare = re.sub(r'\[[^\]]*\]', "", bare)
    for m in re.finditer(r'(?<![\w.$])([a-zA-Z_:][\w:]*)\b(?!\s*\()', bare):
        name = m.group(1)
        if name not in PROMQL_WORDS and not any(name == f for f, _ in found):
            found.append((name, []))
    return found


def grouping_labels(expr):
    labels = set()
    for m in re.finditer(r'\b(?:by|without|on|ignoring)\s*\(([^)]*)\)', expr):
        labels |= {l.strip() for l in m.group(1).split(",") if l.strip()}
    return labels


def recorded_methods():
    """Every method label the server records (CallRecorder calls in server/)."""
    methods = set()
    server = os.path.join(SOURCE, "server")
    for name in os.listdir(server):
        if name.endswith(".cc"):
            with open(os.path.join(server, name)) as f:
                methods |= set(re.findall(r'CallRecorder\s+\w+\(ctx_->metrics,\s*"([^"]+)"', f.read()))
    return methods


def status_codes():
    with open(os.path.join(SOURCE, "server", "metrics.cc")) as f:
        return set(re.findall(r'return "([A-Z_]+)";', f.read()))


class MonitoringTest(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        cls.work = tempfile.mkdtemp(prefix="monitoring_test.", dir=os.environ.get("TEST_TMPDIR"))
        fixture = os.path.join(BUILD, "test-fixtures", "tiny-model")
        subprocess.run(["bash", os.path.join(SOURCE, "tests", "common", "tiny_model.sh"), BUILD, fixture],
                       check=True)
        cls.map_foray = os.path.join(fixture, "sim", "map")
        query = os.path.join(fixture, "sim", "query")
        target = f"127.0.0.1:{free_port()}"
        metrics = f"127.0.0.1:{free_port()}"
        log = open(os.path.join(cls.work, "server.log"), "w")
        server = subprocess.Popen(
            [SERVER, "--model-dir", os.path.join(fixture, "model"), "--data-dir", os.path.join(cls.work, "routes"),
             "--listen", target, "--metrics-address", metrics], stdout=log, stderr=subprocess.STDOUT)
        try:
            deadline = time.time() + 120
            while run([PROBE, "--target", target, "--timeout", "1"]).returncode != 0:
                if server.poll() is not None or time.time() > deadline:
                    raise AssertionError("radarplace-server did not start: " + open(log.name).read()[-2000:])
                time.sleep(0.2)
            # Generous deadlines: under `ctest -j` on a busy machine an embedding can take seconds.
            client = [CLIENT, "--target", target, "--deadline", "120"]
            for args in (["teach", "--route", "r1", "--foray", cls.map_foray, "--run-name", "map"],
                         ["localize", "--route", "r1", "--foray", query, "--limit", "3", "--stream",
                          "--out", os.path.join(cls.work, "stream.csv")],
                         ["localize", "--route", "r1", "--foray", query, "--limit", "2",
                          "--out", os.path.join(cls.work, "unary.csv")]):
                done = run(client + args)
                assert done.returncode == 0, f"radarplace-client {args[0]}: {done.stderr[-2000:]}"
            # A route nobody uploaded: a NOT_FOUND series, as RadarplaceRoutesUnavailable reads.
            assert run(client + ["localize", "--route", "nowhere", "--foray", query, "--limit", "1",
                                 "--out", os.path.join(cls.work, "none.csv")]).returncode == 1
            with urllib.request.urlopen(f"http://{metrics}/metrics", timeout=10) as page:
                cls.scrape = Scrape(page.read().decode())
        finally:
            server.terminate()
            server.wait(timeout=60)
            log.close()

    @classmethod
    def tearDownClass(cls):
        shutil.rmtree(cls.work, ignore_errors=True)

    def test_the_server_exports_what_it_did(self):
        s = self.scrape
        with open(os.path.join(self.map_foray, "radar.timestamps")) as f:
            places = len([line for line in f if line.strip()])
        self.assertEqual(s.value("radarplace_serving"), 1)
        self.assertEqual(s.value("radarplace_routes"), 1)
        self.assertEqual(s.value("radarplace_places"), places)
        self.assertEqual(s.value("radarplace_localizations_total"), 5)  # 3 streamed + 2 unary
        self.assertEqual(s.value("radarplace_localize_streams"), 0)    # the stream has ended
        self.assertEqual(s.value("radarplace_requests_total", method="MapService/LocalizeStream.message",
                                 code="OK"), 3)
        self.assertEqual(s.value("radarplace_requests_total", method="MapService/GetRoute",
                                 code="NOT_FOUND"), 1)
        self.assertGreater(s.value("radarplace_embed_batch_images_count"), 0)

    def test_every_metric_and_label_used_is_exported(self):
        methods, codes = recorded_methods(), status_codes()
        self.assertIn("MapService/LocalizeStream.message", methods)
        self.assertIn("UNAVAILABLE", codes)
        known_values = {"method": methods, "code": codes, "accepted": {"true", "false"}}
        for where, expr in expressions():
            used = selectors(expr)
            self.assertTrue(used, f"{where}: no metric in {expr!r}")
            available = set(TARGET_LABELS)
            for metric, matchers in used:
                self.assertTrue(metric in self.scrape.labels, f"{where}: /metrics has no {metric}")
                labels = set(self.scrape.labels[metric]) | TARGET_LABELS
                available |= labels
                for label, op, value in matchers:
                    self.assertIn(label, labels, f"{where}: {metric} has no label {label!r}")
                    if label in known_values and value and not value.startswith("$"):
                        alternatives = value.split("|") if op in ("=~", "!~") else [value]
                        for alternative in alternatives:
                            self.assertIn(alternative, known_values[label],
                                          f"{where}: {label}={alternative!r} is never recorded")
            for label in grouping_labels(expr):
                self.assertIn(label, available, f"{where}: groups by {label!r}, which no metric there has")

    def test_template_variables_query_exported_metrics(self):
        with open(DASHBOARD) as f:
            dashboard = json.load(f)
        for variable in dashboard["templating"]["list"]:
            if variable["type"] != "query":
                continue
            m = re.fullmatch(r"label_values\((\w+),\s*(\w+)\)", variable["query"]["query"])
            self.assertTrue(m, variable["query"])
            self.assertIn(m.group(1), self.scrape.labels)
            self.assertIn(m.group(2), set(self.scrape.labels[m.group(1)]) | TARGET_LABELS)

    def test_expressions_are_valid_promql(self):
        checked = run(["promtool", "check", "rules", ALERTS])
        self.assertEqual(checked.returncode, 0, checked.stdout + checked.stderr)
        rules = [{"record": f"radarplace:dashboard_{i}", "expr": dashboard_as_promql(expr)}
                 for i, (where, expr) in enumerate(expressions()) if where.startswith("dashboard")]
        path = os.path.join(self.work, "dashboard-rules.yaml")
        with open(path, "w") as f:
            yaml.safe_dump({"groups": [{"name": "dashboard", "rules": rules}]}, f)
        checked = run(["promtool", "check", "rules", path])
        self.assertEqual(checked.returncode, 0, checked.stdout + checked.stderr)
        self.assertIn(f"SUCCESS: {len(rules)} rules found", checked.stdout)

    def test_alerts_fire_when_they_should(self):
        tested = run(["promtool", "test", "rules", "alerts_test.yaml"], cwd=os.path.join(SOURCE, "tests", "deploy"))
        self.assertEqual(tested.returncode, 0, tested.stdout + tested.stderr)
        # Every alert has a test case.
        with open(ALERTS) as f:
            alerts = {r["alert"] for g in yaml.safe_load(f)["groups"] for r in g["rules"]}
        with open(os.path.join(SOURCE, "tests", "deploy", "alerts_test.yaml")) as f:
            cases = yaml.safe_load(f)["tests"]
        firing = {c["alertname"] for t in cases for c in t["alert_rule_test"] if c["exp_alerts"]}
        self.assertEqual(sorted(alerts - firing), [], "alerts no test makes fire")

    def test_metrics_page_passes_promtool_lint(self):
        linted = run(["promtool", "check", "metrics"], input=self.scrape.text)
        self.assertEqual(linted.returncode, 0, linted.stdout + linted.stderr)

    def test_kustomization_ships_both_files(self):
        with open(os.path.join(SOURCE, "deploy", "kubernetes", "kustomization.yaml")) as f:
            generators = {g["name"]: g for g in yaml.safe_load(f)["configMapGenerator"]}
        dashboard = generators["radarplace-grafana-dashboard"]
        self.assertEqual(dashboard["files"], ["monitoring/radarplace-dashboard.json"])
        self.assertEqual(dashboard["options"]["labels"]["grafana_dashboard"], "1")
        self.assertEqual(generators["radarplace-alerts"]["files"], ["monitoring/radarplace-alerts.yaml"])
        with open(DASHBOARD) as f:
            panels = json.load(f)["panels"]
        ids = [p["id"] for p in panels]
        self.assertEqual(len(ids), len(set(ids)), "panel ids must be unique")
        for p in panels:
            self.assertLessEqual(p["gridPos"]["x"] + p["gridPos"]["w"], 24, p["title"])
            if p["type"] != "row":
                self.assertEqual(p["datasource"]["uid"], "${datasource}", p["title"])


if __name__ == "__main__":
    unittest.main(argv=[sys.argv[0], "-v"])
