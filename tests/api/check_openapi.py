#!/usr/bin/python3
"""The OpenAPI document against the real server: every registered route is documented, every
documented route answers, and real responses (successes and errors) validate against the
documented schemas, for the statuses the document lists.
   check_openapi.py CDNC_SERVER WEB_ROOT"""
import json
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
    assert spec["openapi"].startswith("3.1"), spec["openapi"]
    components = spec["components"]
    for name, schema in components["schemas"].items():
        jsonschema.Draft202012Validator.check_schema(schema)

    def validator(schema):
        return jsonschema.Draft202012Validator(dict(schema, components=components))

    def schema_of(name):
        return validator({"$ref": f"#/components/schemas/{name}"})

    documented = {(m.upper(), p) for p, item in spec["paths"].items() for m in item if m != "parameters"}

    server = Server(binary, web_root, "--max-runs", "1")
    try:
        served = json.loads(server.request("GET", "/api/openapi.json")[2])
        if served != spec:
            fail("GET /api/openapi.json is not the document in the web root")
        registered = server.routes()
        if not registered:
            fail("no routes found in the server's debug log")
        for route in sorted(registered - documented):
            fail(f"registered but not documented: {route}")
        for route in sorted(documented - registered):
            fail(f"documented but not registered: {route}")
        live = documented & registered

        # Runs to point {id} at: one done, one cancelled (for the 409s).
        small = {"trajectory": {"duration": 1.0}, "sample_time": 0.1, "substeps": 2,
                 "pso": {"particles": 3, "iterations": 2}, "tuning": {"horizon": 3}}
        run_request = schema_of("RunRequest")
        run_request.validate(small)
        status, _, body = server.request("POST", "/api/runs", small)
        assert status == 201, body
        done = json.loads(body)["id"]
        server.wait_for(done, {"done"})
        status, _, body = server.request("POST", "/api/runs", dict(small, realtime_factor=1.0,
                                                                     trajectory={"duration": 60}))
        cancelled = json.loads(body)["id"]
        server.request("DELETE", f"/api/runs/{cancelled}", raw=b"")

        # A finished study for /api/studies/{id} (issue 11).
        study_body = {"base": {"controller": {"kind": "kanayama"}, "trajectory": {"duration": 4.0}},
                      "trials": 3, "variations": [{"field": "robot.mass", "uniform": [8, 12]}]}
        schema_of("StudyRequest").validate(study_body)
        status, _, body = server.request("POST", "/api/studies", study_body)
        assert status == 201, body
        study = json.loads(body)["id"]
        for _ in range(200):
            if json.loads(server.request("GET", f"/api/studies/{study}")[2])["status"] == "done":
                break
            time.sleep(0.05)

        def check(method, path_pattern, path, body=None, raw=None, headers=None, expect=None):
            """One request, its status documented for the route, its body valid."""
            operation = spec["paths"][path_pattern][method.lower()]
            status, res_headers, payload = server.request(method, path, body, headers, raw)
            where = f"{method} {path} → {status}"
            if expect is not None and status != expect:
                fail(f"{where}: expected {expect}: {payload[:300]!r}")
            response = operation["responses"].get(str(status))
            if response is None:
                fail(f"{where}: status {status} is not documented")
                return status, payload
            if "$ref" in response:
                response = components["responses"][response["$ref"].split("/")[-1]]
            content = response.get("content", {})
            ctype = res_headers.get("Content-Type", "").split(";")[0].strip()
            if content and ctype not in content:
                fail(f"{where}: Content-Type {ctype} not among {list(content)}")
                return status, payload
            if ctype == "application/json":
                try:
                    document = json.loads(payload)
                except ValueError:
                    fail(f"{where}: not JSON")
                    return status, payload
                errors = list(validator(content[ctype]["schema"]).iter_errors(document))
                for e in errors[:3]:
                    fail(f"{where}: {e.message} at {list(e.absolute_path)}")
            return status, payload

        for method, pattern in sorted(live):
            if pattern.startswith("/api/optimizers"):
                continue  # check_optimizers.py: a comparison of its own, validated against these schemas
            path = pattern.replace("{id}", study if pattern.startswith("/api/studies/") else done)
            body = {} if method == "POST" else None
            if (method, pattern) == ("POST", "/api/studies"):
                body = study_body
            if (method, pattern) in {("DELETE", "/api/studies/{id}"), ("GET", "/api/studies/{id}/events")}:
                continue  # below
            if (method, pattern) == ("POST", "/sign-in"):
                continue  # a form that answers 303 with a cookie: check_access.py's sessions
            if (method, pattern) == ("DELETE", "/api/runs/{id}"):
                continue  # below, on a run of its own
            if (method, pattern) == ("POST", "/api/simulate"):
                body = {"trajectory": {"duration": 0.8}, "weights": [0.0] * 17}
            if (method, pattern) in {("POST", "/api/runs"), ("POST", "/api/compare")}:
                body = small
            if (method, pattern) == ("GET", "/api/runs/{id}/events"):
                continue  # a stream: below
            status, _ = check(method, pattern, path, body)
            if status >= 400:
                fail(f"{method} {path}: documented route answered {status}")

        # The event stream of the finished run: documented event types, data valid.
        status, headers, payload = server.request("GET", f"/api/runs/{done}/events")
        if status != 200 or not headers.get("Content-Type", "").startswith("text/event-stream"):
            fail(f"events: {status} {headers.get('Content-Type')}")
        description = spec["paths"]["/api/runs/{id}/events"]["get"]["description"]
        sample = schema_of("Sample")
        run_status = schema_of("RunStatus")
        swarm_record = schema_of("SwarmRecord")
        plan = schema_of("Plan")
        prediction = schema_of("Prediction")
        iteration = validator({"type": "object", "required": ["iteration", "best_mse"],
                               "properties": {"iteration": {"type": "integer"},
                                              "best_mse": {"type": ["number", "null"]}},
                               "additionalProperties": False})
        for block in payload.decode().strip().split("\n\n"):
            lines = dict(line.split(": ", 1) for line in block.split("\n"))
            if f"`{lines['event']}`" not in description:
                fail(f"event type {lines['event']} is not described")
            data = json.loads(lines["data"])
            if lines["event"] == "sample":
                sample.validate(data)
            elif lines["event"] == "swarm":
                swarm_record.validate(data)
            elif lines["event"] == "iteration":
                iteration.validate(data)
            elif lines["event"] == "plan":
                plan.validate(data)
            elif lines["event"] == "prediction":
                prediction.validate(data)
            else:
                run_status.validate(data["status"])

        # controller.kind mpc (issue 20): a simulation and a run's result carry plans, its stream
        # one `plan` event per sample.
        check("POST", "/api/simulate", "/api/simulate",
              {"controller": {"kind": "mpc"}, "trajectory": {"duration": 2.0}}, expect=200)
        status, _, body = server.request("POST", "/api/runs", {
            "controller": {"kind": "mpc"}, "tuning": {"mode": "offline", "horizon": 5},
            "trajectory": {"duration": 2.0}, "pso": {"particles": 2, "iterations": 1}})
        mpc_run = json.loads(body)["id"]
        server.wait_for(mpc_run, {"done"})
        check("GET", "/api/runs/{id}/result", f"/api/runs/{mpc_run}/result", expect=200)
        status, headers, payload = server.request("GET", f"/api/runs/{mpc_run}/events")
        plans = 0
        for block in payload.decode().strip().split("\n\n"):
            lines = dict(line.split(": ", 1) for line in block.split("\n"))
            if lines["event"] == "plan":
                plan.validate(json.loads(lines["data"]))
                plans += 1
        if plans != 5:
            fail(f"mpc run events: {plans} plan events, expected 5")

        # The study's event stream: documented types; trial data are TrialLines.
        status, headers, payload = server.request("GET", f"/api/studies/{study}/events")
        if status != 200 or not headers.get("Content-Type", "").startswith("text/event-stream"):
            fail(f"study events: {status} {headers.get('Content-Type')}")
        description = spec["paths"]["/api/studies/{id}/events"]["get"]["description"]
        trial_line = schema_of("TrialLine")
        trials_seen = 0
        for block in payload.decode().strip().split("\n\n"):
            lines = dict(line.split(": ", 1) for line in block.split("\n"))
            if f"`{lines['event']}`" not in description:
                fail(f"study event type {lines['event']} is not described")
            data = json.loads(lines["data"])
            if lines["event"] == "trial":
                trial_line.validate(data)
                trials_seen += 1
            else:
                run_status.validate(data["status"])
        if trials_seen != 3:
            fail(f"study events: {trials_seen} trial events, expected 3")
        for line in server.request("GET", f"/api/studies/{study}/trials")[2].decode().splitlines():
            trial_line.validate(json.loads(line))
        check("GET", "/api/studies/{id}", "/api/studies/999999", expect=404)
        check("DELETE", "/api/studies/{id}", f"/api/studies/{study}", raw=b"", expect=409)
        check("POST", "/api/studies", "/api/studies", {"trials": 0}, expect=400)
        check("POST", "/api/studies", "/api/studies", dict(study_body, run="999"), expect=400)
        status, _, body = server.request("POST", "/api/studies", dict(study_body, trials=100000,
                                                                        base={"trajectory": {"duration": 120.0}, "controller": {"kind": "kanayama"}}))
        victim_study = json.loads(body)["id"]
        check("DELETE", "/api/studies/{id}", f"/api/studies/{victim_study}", raw=b"", expect=200)

        # Error documents, each with a status the route documents.
        check("GET", "/api/runs/{id}", "/api/runs/999999", expect=404)
        check("GET", "/api/runs/{id}/result", f"/api/runs/{cancelled}/result", expect=409)
        check("GET", "/api/runs/{id}/result.csv", f"/api/runs/{cancelled}/result.csv", expect=409)
        check("DELETE", "/api/runs/{id}", f"/api/runs/{cancelled}", raw=b"", expect=409)
        status, _, body = server.request("POST", "/api/runs", dict(small, realtime_factor=1.0,
                                                                     trajectory={"duration": 60}))
        victim = json.loads(body)["id"]
        check("DELETE", "/api/runs/{id}", f"/api/runs/{victim}", raw=b"", expect=200)
        check("POST", "/api/runs", "/api/runs", {"pso": {"particles": 0}}, expect=400)
        check("POST", "/api/runs", "/api/runs", raw=b"{not json", expect=400)
        check("POST", "/api/runs", "/api/runs", raw=b" " * (2 << 20), expect=413)
        check("POST", "/api/simulate", "/api/simulate", {"nonsense": 1}, expect=400)
        check("GET", "/api/runs", "/api/runs?limit=0", expect=400)
        check("GET", "/api/runs", "/api/runs?limit=1", expect=200)
        check("GET", "/api/runs", "/api/runs?group=x", expect=400)
        check("GET", "/api/config", "/api/config?kind=kanayama", expect=200)
        check("GET", "/api/config", "/api/config?kind=pid", expect=400)
        # Waypoint paths (issue 19): the kind's fields, the preview, results with warnings.
        check("GET", "/api/config", "/api/config?trajectory=waypoints", expect=200)
        check("GET", "/api/config", "/api/config?trajectory=spiral", expect=400)
        fast = {"kind": "waypoints", "points": [[0, 0], [1, 0], [1, 1]], "times": [0, 1, 2]}
        check("POST", "/api/paths/preview", "/api/paths/preview", {"trajectory": fast}, expect=200)
        check("POST", "/api/paths/preview", "/api/paths/preview",
              {"trajectory": dict(fast, points=[[0, 0], [0, 0], [1, 1]])}, expect=400)
        check("POST", "/api/simulate", "/api/simulate",
              {"trajectory": fast, "controller": {"kind": "kanayama"}}, expect=200)
        check("POST", "/api/compare", "/api/compare", dict(small, weights=[0.0] * 17), expect=400)
        check("PUT" if False else "GET", "/api/runs/{id}/events", f"/api/runs/{done}/events?last_event_id=x", expect=400)
        # Issue 23: labels, the long poll, query parameters and Content-Types.
        status, _, body = server.request("POST", "/api/runs", dict(small, label="openapi-sweep"))
        labelled = json.loads(body)["id"]
        check("GET", "/api/runs/{id}", f"/api/runs/{labelled}?wait=30", expect=200)
        _, listed = check("GET", "/api/runs", "/api/runs?label=openapi-sweep&limit=5", expect=200)
        if [r["id"] for r in json.loads(listed)["runs"]] != [labelled]:
            fail(f"?label=openapi-sweep listed {listed[:200]!r}")
        check("GET", "/api/runs/{id}", f"/api/runs/{done}?wait=61", expect=400)
        check("GET", "/api/runs", "/api/runs?colour=red", expect=400)
        check("POST", "/api/runs", "/api/runs", dict(small, label="x" * 65), expect=400)
        check("POST", "/api/runs", "/api/runs", raw=b"{}", headers={"Content-Type": "text/plain"}, expect=415)
        check("POST", "/api/simulate", "/api/simulate", raw=json.dumps(
            {"trajectory": {"duration": 0.8}, "weights": [0.0] * 17}).encode(),
            headers={"Content-Type": "application/x-www-form-urlencoded"}, expect=415)
        status, headers, payload = server.request("PUT", "/api/runs", raw=b"{}")
        if status != 405 or "405" not in spec["paths"]["/api/runs"]["post"]["responses"]:
            fail(f"PUT /api/runs → {status}: 405 must be documented")
        else:
            validator({"$ref": "#/components/schemas/Error"}).validate(json.loads(payload))

        # The schema's ranges agree with the server's validation: a value past a documented
        # bound is refused by both, one at the bound accepted by both.
        config = json.loads(server.request("GET", "/api/config")[2])
        schema_of("Config").validate(config)
        for field, bad, good in [(("pso", "particles"), 1001, 1000), (("substeps",), 0, 1),
                                 (("pso", "inertia"), 2.5, 2.0), (("sample_time",), 0, 0.4),
                                 (("trajectory", "kind"), "square", "circle"),
                                 (("pso", "seed"), 2**53 + 1, 2**53)]:
            for value, accepted in ((bad, False), (good, True)):
                doc = {"trajectory": {"duration": 0.8}, "weights": [0.0] * 17}
                target = doc
                for key in field[:-1]:
                    target = target.setdefault(key, {})
                target[field[-1]] = value
                schema_ok = not list(schema_of("SimulateRequest").iter_errors(doc))
                status, _, payload = server.request("POST", "/api/simulate", doc)
                name = ".".join(field)
                if schema_ok != accepted or (status == 200) != accepted:
                    fail(f"{name} = {value}: schema {'accepts' if schema_ok else 'refuses'}, "
                         f"server {status}")
                if not accepted and json.loads(payload).get("field") != name:
                    fail(f"{name} = {value}: error field {json.loads(payload).get('field')}")
    finally:
        server.stop()
    if failures:
        print(f"{len(failures)} failure(s)")
        return 1
    print(f"ok: {len(live)} routes checked, {len(documented)} documented")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1], sys.argv[2]))
