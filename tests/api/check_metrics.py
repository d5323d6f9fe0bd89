#!/usr/bin/python3
"""GET /metrics parsed by prometheus_client's text parser: the series, their types and labels,
route labels that are patterns, a consistent histogram, and counters that count.
   check_metrics.py CDNC_SERVER WEB_ROOT"""
import json
import sys
import time

from prometheus_client.parser import text_string_to_metric_families

from cdnc_server import Server


def scrape(server):
    status, headers, body = server.request("GET", "/metrics")
    assert status == 200, status
    ctype = headers.get("Content-Type", "")
    assert ctype.startswith("text/plain") and "version=0.0.4" in ctype, ctype
    families = {f.name: f for f in text_string_to_metric_families(body.decode())}
    return families


def request_counts(families):
    return {(s.labels["method"], s.labels["route"], s.labels["status"]): s.value
            for s in samples(families["cdnc_http_requests"], "cdnc_http_requests_total")} \
        if "cdnc_http_requests" in families else {}


def scrape_after(server, method, route, status, count, seconds=5.0):
    """Scrapes until the request counter (method, route, status) reaches `count`: the server
    counts a request once its response has been written, so the last response can reach us a
    moment before its count does (seen on a busy machine)."""
    deadline = time.monotonic() + seconds
    while True:
        families = scrape(server)
        if request_counts(families).get((method, route, status), 0) >= count or time.monotonic() > deadline:
            return families
        time.sleep(0.02)


def samples(family, name=None):
    return [s for s in family.samples if name is None or s.name == name]


def main(binary, web_root):
    server = Server(binary, web_root)
    try:
        before = scrape(server)
        for name, kind in [("cdnc_runs", "gauge"), ("cdnc_run_queue_depth", "gauge"),
                           ("cdnc_event_streams_open", "gauge"), ("cdnc_plant_substeps", "counter"),
                           ("cdnc_build_info", "gauge"), ("cdnc_http_requests", "counter"),
                           ("cdnc_http_request_duration_seconds", "histogram")]:
            if name.startswith("cdnc_http") and name not in before:
                continue  # no request finished yet before the first scrape
            assert name in before, f"{name} missing: {sorted(before)}"
            assert before[name].type == kind, f"{name} is {before[name].type}, not {kind}"
        version = json.loads(server.request("GET", "/api/health")[2])["version"]
        info = samples(before["cdnc_build_info"])
        assert len(info) == 1 and info[0].labels == {"version": version} and info[0].value == 1, info
        statuses = {s.labels["status"]: s.value for s in samples(before["cdnc_runs"])}
        assert set(statuses) == {"queued", "running", "done", "failed", "cancelled", "interrupted"}, statuses
        assert all(v == 0 for v in statuses.values()), statuses
        substeps0 = samples(before["cdnc_plant_substeps"], "cdnc_plant_substeps_total")[0].value

        # A simulation of 2 samples advances the plant once: substeps (10) RK4 substeps.
        status, _, _ = server.request("POST", "/api/simulate",
                                      {"trajectory": {"duration": 0.8}, "weights": [0.0] * 17})
        assert status == 200
        after_sim = scrape(server)
        substeps1 = samples(after_sim["cdnc_plant_substeps"], "cdnc_plant_substeps_total")[0].value
        assert substeps1 - substeps0 == 10, (substeps0, substeps1)

        # A run: counted by status once done; its substeps counted.
        small = {"trajectory": {"duration": 1.0}, "sample_time": 0.1, "substeps": 2,
                 "pso": {"particles": 3, "iterations": 2}, "tuning": {"horizon": 3}}
        status, _, body = server.request("POST", "/api/runs", small)
        run_id = json.loads(body)["id"]
        server.wait_for(run_id, {"done"})
        for _ in range(3):
            server.request("GET", f"/api/runs/{run_id}")
        server.request("GET", "/api/runs/424242")
        server.request("GET", "/api/nothing-here")
        after = scrape_after(server, "GET", "unmatched", "404", 1)
        statuses = {s.labels["status"]: s.value for s in samples(after["cdnc_runs"])}
        assert statuses["done"] == 1 and statuses["running"] == 0, statuses
        assert samples(after["cdnc_plant_substeps"], "cdnc_plant_substeps_total")[0].value > substeps1

        requests = request_counts(after)
        assert requests.get(("GET", "/api/runs/{id}", "200"), 0) >= 4, requests  # wait_for polls too
        assert requests.get(("GET", "/api/runs/{id}", "404")) == 1, requests
        assert requests.get(("POST", "/api/runs", "201")) == 1, requests
        assert requests.get(("GET", "unmatched", "404")) == 1, requests
        assert not any(route.startswith("/api/runs/") and "{" not in route
                       for _, route, _ in requests), "a raw path as a route label"

        histogram = after["cdnc_http_request_duration_seconds"]
        by_route = {}
        for s in histogram.samples:
            key = (s.labels["method"], s.labels["route"])
            by_route.setdefault(key, {"buckets": [], "count": None, "sum": None})
            if s.name.endswith("_bucket"):
                by_route[key]["buckets"].append((float(s.labels["le"]), s.value))
            elif s.name.endswith("_count"):
                by_route[key]["count"] = s.value
            elif s.name.endswith("_sum"):
                by_route[key]["sum"] = s.value
        for key, h in by_route.items():
            values = [v for _, v in sorted(h["buckets"])]
            assert values == sorted(values), (key, values)   # cumulative
            assert h["buckets"][-1][0] == float("inf") and values[-1] == h["count"], (key, h)
            assert h["sum"] >= 0
        assert by_route[("GET", "/api/runs/{id}")]["count"] == requests[("GET", "/api/runs/{id}", "200")] + 1

        # An open event stream is counted while it lasts.
        import http.client
        conn = http.client.HTTPConnection("127.0.0.1", server.port, timeout=10)
        status, _, body = server.request("POST", "/api/runs", dict(small, realtime_factor=1.0,
                                                                     trajectory={"duration": 30}))
        paced = json.loads(body)["id"]
        conn.request("GET", f"/api/runs/{paced}/events")
        res = conn.getresponse()
        res.read1(64)
        # The stream's first bytes may be the run's `queued` status: the paced worker starts it
        # a moment later (a sanitizer build, a busy machine), so wait for `running`.
        for _ in range(200):
            if json.loads(server.request("GET", f"/api/runs/{paced}")[2])["status"] == "running":
                break
            time.sleep(0.05)
        during = scrape(server)
        assert samples(during["cdnc_event_streams_open"])[0].value == 1
        assert {s.labels["status"]: s.value for s in samples(during["cdnc_runs"])}["running"] == 1
        server.request("DELETE", f"/api/runs/{paced}", raw=b"")
        conn.close()
    finally:
        server.stop()
    print("ok")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1], sys.argv[2]))
