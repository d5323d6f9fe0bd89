#!/usr/bin/python3
"""POST /api/optimizers against the real server: a comparison runs as work in the runs' queue,
its progress and summary validate against the OpenAPI schemas and agree with `cdnc
optimizers`, bad requests are 400s naming the field, DELETE cancels, a final one is a 409.
   check_optimizers.py CDNC_SERVER WEB_ROOT"""
import json
import os
import subprocess
import sys
import time

import jsonschema

from cdnc_server import Server

failures = []


def fail(message):
    failures.append(message)
    print("FAIL:", message)


def main(binary, web_root):
    with open(f"{web_root}/openapi.json", encoding="utf-8") as f:
        spec = json.load(f)
    components = spec["components"]

    def schema_of(name):
        return jsonschema.Draft202012Validator({"$ref": f"#/components/schemas/{name}", "components": components})

    small = {"controller": {"kind": "kanayama"}, "trajectory": {"duration": 4.0},
             "pso": {"particles": 8, "iterations": 2},
             "tuning": {"mode": "offline", "cmaes": {"population": 8}, "xnes": {"population": 8},
                        "sade": {"population": 8}}}
    body = {"config": small, "seeds": "1-2", "optimizers": "pso,cmaes,sade"}
    schema_of("OptimizerRequest").validate(body)
    server = Server(binary, web_root, "--max-runs", "1")
    try:
        status, headers, payload = server.request("POST", "/api/optimizers", body)
        if status != 201:
            fail(f"POST /api/optimizers: {status} {payload[:300]!r}")
            return
        created = json.loads(payload)
        if headers.get("Location") != f"/api/optimizers/{created['id']}":
            fail(f"Location {headers.get('Location')}")
        doc = None
        for _ in range(600):
            status, _, payload = server.request("GET", f"/api/optimizers/{created['id']}")
            doc = json.loads(payload)
            if doc["status"] in ("done", "failed", "cancelled"):
                break
            time.sleep(0.05)
        errors = list(schema_of("OptimizerComparison").iter_errors(doc))
        for e in errors[:3]:
            fail(f"GET /api/optimizers/id: {e.message} at {list(e.absolute_path)}")
        if doc["status"] != "done" or doc["runs_done"] != 6 or doc["runs_total"] != 6:
            fail(f"comparison not done with 6 runs: {doc['status']} {doc['runs_done']}/{doc['runs_total']}")
        else:
            names = [o["optimizer"] for o in doc["summary"]["optimizers"]]
            if names != ["pso", "cmaes", "sade"]:
                fail(f"summary optimizers {names}")
            cli = os.path.join(os.path.dirname(binary), "..", "cli", "cdnc")
            if os.path.exists(cli):
                out = subprocess.run([cli, "optimizers", "--seeds", "1-2", "--optimizers", "pso,cmaes,sade", "-"],
                                     input=json.dumps(small), capture_output=True, text=True, timeout=120)
                expected = json.loads(out.stdout)
                got = doc["summary"]
                for s in (expected, got):
                    for o in s["optimizers"]:
                        o.pop("evaluations_per_second")
                if expected != got:
                    fail("the route's summary differs from cdnc optimizers' (but the rate)")
        status, _, payload = server.request("GET", "/api/optimizers")
        listing = json.loads(payload)
        if status != 200 or listing["comparisons"][0]["id"] != created["id"]:
            fail(f"GET /api/optimizers: {status} {payload[:200]!r}")
        status, _, payload = server.request("DELETE", f"/api/optimizers/{created['id']}", raw=b"")
        if status != 409:
            fail(f"DELETE of a done comparison: {status}, expected 409")

        # Bad requests name the field.
        for bad, field in ((dict(body, seeds="5-1"), "seeds"), (dict(body, optimizers="pso,bfgs"), "optimizers"),
                           (dict(body, config={"tuning": {"cmaes": {"sigma0": 2}}}), "config.tuning.cmaes.sigma0"),
                           (dict(body, budget=3), "budget")):
            status, _, payload = server.request("POST", "/api/optimizers", bad)
            answer = json.loads(payload)
            if status != 400 or answer.get("field") != field:
                fail(f"bad request {bad}: {status} {answer}, expected 400 naming {field}")
        status, _, _ = server.request("GET", "/api/optimizers/999")
        if status != 404:
            fail(f"GET of an unknown comparison: {status}")

        # A long comparison, cancelled while it runs or waits.
        status, _, payload = server.request("POST", "/api/optimizers", {"seeds": "1-15"})
        long_id = json.loads(payload)["id"]
        status, _, payload = server.request("DELETE", f"/api/optimizers/{long_id}", raw=b"")
        if status != 200 or json.loads(payload)["status"] != "cancelled":
            fail(f"DELETE of a running comparison: {status} {payload[:200]!r}")
        # The worker is free again: a run completes.
        status, _, payload = server.request("POST", "/api/runs", {"trajectory": {"duration": 1.0}, "sample_time": 0.1,
                                                                  "substeps": 2, "pso": {"particles": 3, "iterations": 2},
                                                                  "tuning": {"horizon": 3}})
        server.wait_for(json.loads(payload)["id"], {"done"}, timeout=60)
    finally:
        server.stop()


if __name__ == "__main__":
    main(sys.argv[1], sys.argv[2])
    print("FAIL" if failures else "PASS", f"{len(failures)} failures")
    sys.exit(1 if failures else 0)
