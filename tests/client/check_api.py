#!/usr/bin/env python3
"""The Python client against the real server: every method, the resume of a cut event stream,
paging, each error class, a token, the golden check against `cdnc simulate`, and the OpenAPI
document's routes against the client's methods.

usage (through in_venv.py): check_api.py CDNC_SERVER CDNC WEB_ROOT
Prints one PASS/FAIL line per check; exits 1 on any failure.
"""
import itertools
import json
import math
import os
import re
import subprocess
import sys
import threading
import time
import traceback

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, os.path.join(HERE, "..", "api"))
sys.path.insert(0, HERE)
import cdnc_client  # noqa: E402  (the installed copy, never the source tree)
from cdnc_client import (COLUMNS, Busy, Client, ConfigError, Conflict, ConnectionFailed, Done,  # noqa: E402
                         Iteration, NotFound, Sample, Status, Swarm, TrialEvent)
from cdnc_server import Server  # noqa: E402
from fixtures import CuttingProxy, RecordingClient, Stub  # noqa: E402

SERVER, CDNC, WEB = sys.argv[1:4]
failures = 0

# A run that tunes in well under a second: offline PSO, 4 particles, 3 iterations, 8 s of path.
TINY = {"tuning": {"mode": "offline"}, "pso": {"particles": 4, "iterations": 3},
        "trajectory": {"duration": 8.0}}
W_GENTLE = [0.8, 0.1, 0.5, 0.6, 0.1, 0.4, 0.9, 0.1, 0.6,
            0.9, 0.5, 0.7, 0.9, -0.5, -0.7, 0.2, 0.2]


def check(name, ok, detail=""):
    global failures
    print(("PASS " if ok else "FAIL ") + name + ("" if ok else ": " + str(detail)[:600]), flush=True)
    failures += 0 if ok else 1


def raises(fn, cls):
    try:
        fn()
    except cls as e:
        return e
    except Exception as e:  # noqa: BLE001 - reported as the wrong class
        return AssertionError(f"raised {type(e).__name__}: {e}, not {cls.__name__}")
    return AssertionError(f"raised nothing, not {cls.__name__}")


def section(name, fn):
    """Runs one group of checks; an exception in it is a failure, not the end of the file."""
    try:
        fn()
    except Exception:  # noqa: BLE001
        check(name + " (raised)", False, traceback.format_exc().strip().splitlines()[-1])


def installed():
    venv = os.environ.get("CDNC_CLIENT_VENV", "")
    check("the check imports the pip-installed package", bool(venv) and
          cdnc_client.__file__.startswith(venv), cdnc_client.__file__)


def service(c):
    check("health", c.health()["status"] == "ok")
    check("session", c.session() == {"role": "full", "auth": False})
    doc = c.openapi()
    check("openapi", doc["openapi"].startswith("3.") and "/api/runs" in doc["paths"])
    check("metrics", "cdnc_build_info" in c.metrics())
    defaults = c.config()
    check("config()", defaults["pso"]["particles"] == 20 and defaults["controller"]["kind"] == "cdnc",
          defaults.get("pso"))
    kanayama = c.config("kanayama")
    check("config(kind)", kanayama["controller"]["kind"] == "kanayama" and len(kanayama["pso"]["lower"]) == 5,
          kanayama)
    preview = c.preview_path({"kind": "waypoints", "points": [[0, 0], [2, 0], [3, 1]], "speed": 0.5},
                             sample_time=0.5)
    check("preview_path", len(preview["samples"]["x_ref"]) == round(preview["duration"] / 0.5) and
          preview["samples"]["x_ref"][0] == 0 and preview["warnings"] == [], preview.get("warnings"))
    e = raises(lambda: c.preview_path({"kind": "waypoints", "points": [[0, 0], [0, 0]]}), cdnc_client.ConfigError)
    check("preview_path: a bad point raises ConfigError naming it", e.field == "trajectory.points[1]", e)
    kinds = {k.kind: k for k in c.controllers()}
    check("controllers", set(kinds) == {"cdnc", "kanayama", "ramsete", "mpc"} and
          len(kinds["cdnc"].parameters) == 17 and kinds["cdnc"].defaults is None and
          len(kinds["ramsete"].defaults) == 4 and kinds["mpc"].defaults == [40, 20, 0, 1, 0], kinds)


def cli_simulate(request):
    proc = subprocess.run([CDNC, "simulate", "-"], input=json.dumps(request), capture_output=True,
                          text=True, timeout=120)
    if proc.returncode != 0:
        raise RuntimeError(f"cdnc simulate exited {proc.returncode}: {proc.stderr}")
    return json.loads(proc.stdout)


def golden(c):
    cases = {
        "cdnc weights": {"trajectory": {"duration": 40.0}, "weights": W_GENTLE},
        "kanayama textbook gains, circle": {"controller": {"kind": "kanayama"},
                                            "trajectory": {"kind": "circle", "duration": 30.0}},
        "open loop torques": {"torques": [[0.1, -0.1], [0.2, 0.0], [0.0, 0.3]] * 10},
    }
    for name, request in cases.items():
        cli = cli_simulate(request)
        config = {k: v for k, v in request.items() if k not in ("weights", "torques")}
        got = c.simulate(config, weights=request.get("weights"), torques=request.get("torques"))
        same = (got.raw == cli and got.samples == cli["samples"] and got.mse == cli["mse"] and
                got.outcome == cli["outcome"] and (got.metrics.raw if got.metrics else None) == cli.get("metrics"))
        check(f"golden: simulate ({name}) equals `cdnc simulate` to the bit", same,
              {k: (got.raw.get(k) == cli.get(k)) for k in cli})
        check(f"golden: {name} has {len(got.samples)} samples in the 17 columns",
              tuple(got.samples.names) == COLUMNS and len(got.samples) == len(cli["samples"]["t"]) > 0)


def runs(c):
    run_id = c.start_run(TINY)
    check("start_run returns an id", isinstance(run_id, str) and run_id.isdigit(), run_id)
    first = c.run(run_id)
    check("run", first.id == run_id and first.status in ("queued", "running", "done") and
          first.config["pso"]["particles"] == 4, first)
    done = c.wait(run_id, timeout=120)
    check("wait returns the final run", done.status == "done" and done.is_final and
          len(done.weights) == 17, done)
    result = c.result(run_id)
    check("result: samples as columns, metrics, weights",
          len(result.samples["x"]) == 20 and result.weights == done.weights and
          result.metrics.mse == result.mse and result.iterations["iteration"] == [1, 2, 3] and
          result.kind == "cdnc", result)
    csv = c.result_csv(run_id).splitlines()
    check("result_csv", csv[0] == ",".join(COLUMNS) and len(csv) == 21, csv[:2])
    try:
        frame = result.to_frame()
        check("to_frame with pandas", list(frame.columns) == list(COLUMNS) and len(frame) == 20)
    except ImportError as e:
        check("to_frame says how to get pandas", "pip install pandas" in str(e), e)
    saved = sys.modules.get("pandas")
    sys.modules["pandas"] = None  # as if pandas were not installed
    try:
        e = raises(result.to_frame, ImportError)
        check("to_frame without pandas says how to get it", "pip install pandas" in str(e), e)
    finally:
        if saved is None:
            del sys.modules["pandas"]
        else:
            sys.modules["pandas"] = saved

    slow = c.start_run({**TINY, "trajectory": {"duration": 60.0}}, realtime_factor=1.0)
    cancelled = c.cancel(slow)
    check("cancel", cancelled.status == "cancelled", cancelled)
    check("wait on a cancelled run returns it", c.wait(slow, timeout=30).status == "cancelled")
    e = raises(lambda: c.cancel(slow), Conflict)
    check("cancel of a final run raises Conflict with its status",
          isinstance(e, Conflict) and e.status == 409 and e.run_status == "cancelled", e)
    e = raises(lambda: c.result(slow), Conflict)
    check("result of a cancelled run raises Conflict", isinstance(e, Conflict), e)

    live = c.start_run({**TINY, "trajectory": {"duration": 40.0}}, realtime_factor=4.0)
    began = time.monotonic()
    e = raises(lambda: c.wait(live, timeout=1.5), TimeoutError)
    took = time.monotonic() - began
    check("wait(timeout=) raises TimeoutError on time", isinstance(e, TimeoutError) and 1.4 < took < 2.5, (e, took))
    c.cancel(live)


def paging(c):
    ids = [c.start_run({**TINY, "pso": {"particles": 2, "iterations": 1, "seed": s}}) for s in range(5)]
    for i in ids:
        c.wait(i, timeout=120)
    before = len(c.sent)
    listed = [r.id for r in c.runs(limit=2)]
    pages = [s for s in c.sent[before:] if s[1] == "/api/runs"]
    newest_first = [int(i) for i in listed] == sorted((int(i) for i in listed), reverse=True)
    check("runs() iterates over every page, newest first, no duplicate",
          set(ids) <= set(listed) and len(set(listed)) == len(listed) and newest_first, listed)
    check("runs(limit=2) fetched page by page", len(pages) == math.ceil(len(listed) / 2) and len(pages) >= 3 and
          all(p[2].get("limit") == 2 for p in pages), pages)
    before = len(c.sent)
    two = list(itertools.islice(c.runs(limit=2), 2))
    check("runs() is lazy: two runs need one page", len(two) == 2 and
          len([s for s in c.sent[before:] if s[1] == "/api/runs"]) == 1)
    below = [r.id for r in c.runs(before=ids[2])]
    check("runs(before=)", below and all(int(i) < int(ids[2]) for i in below) and ids[1] in below, below)
    check("runs() sends no label or group unless given", all("label" not in p[2] and "group" not in p[2] for p in pages))


def compare(c):
    comparison = c.compare(TINY)
    check("compare starts one run per kind", len(comparison.runs) == 4 and comparison.group >= 1, comparison)
    kinds = {c.wait(i, timeout=120).kind for i in comparison.runs}
    check("compare's runs are the four kinds", kinds == {"cdnc", "kanayama", "ramsete", "mpc"}, kinds)
    mpc = [i for i in comparison.runs if c.wait(i, timeout=120).kind == "mpc"]
    result = c.result(mpc[0]) if mpc else None
    check("compare's mpc result carries one plan per sample",
          result is not None and result.plans is not None and len(result.plans) == len(result.samples["t"]),
          result and result.plans and result.plans[0])
    grouped = [r.id for r in c.runs(group=comparison.group)]
    check("runs(group=)", sorted(grouped) == sorted(comparison.runs), grouped)


def events(c, port):
    run_id = c.start_run(TINY)
    c.wait(run_id, timeout=120)
    whole = list(c.events(run_id))
    ids = [e.id for e in whole]
    types = {type(e) for e in whole}
    samples = [e for e in whole if isinstance(e, Sample)]
    check("events: ids 1..n, typed, Done last", ids == list(range(1, len(ids) + 1)) and
          isinstance(whole[-1], Done) and {Status, Iteration, Swarm, Sample} <= types, types)
    result = c.result(run_id)
    check("events: the samples are the result's", [s.x for s in samples] == result.samples["x"] and
          whole[-1].mse == result.mse and whole[-1].metrics.rms_position == result.metrics.rms_position)
    tail = list(c.events(run_id, last_event_id=ids[-5]))
    check("events(last_event_id=) starts after it", [e.id for e in tail] == ids[-4:], [e.id for e in tail])

    # a finished run's replay cut after 3000 bytes, then a live run cut twice mid-stream
    proxy = CuttingProxy(port, f"/api/runs/{run_id}/events", after=3000)
    try:
        resumed = list(Client(f"http://127.0.0.1:{proxy.port}", reconnect_delay=0.05).events(run_id))
        heads = [h for h in proxy.requests if f"/api/runs/{run_id}/events" in h]
        check("resume after a cut: every event once, none missing",
              [e.id for e in resumed] == ids and [e.raw for e in resumed] == [e.raw for e in whole],
              [e.id for e in resumed][:50])
        check("resume after a cut sends Last-Event-ID", proxy.cut == 1 and len(heads) == 2 and
              re.search(r"(?i)last-event-id: [1-9]\d*", heads[1]) is not None, heads)
    finally:
        proxy.close()
    live = c.start_run({**TINY, "trajectory": {"duration": 20.0}}, realtime_factor=20.0)
    proxy = CuttingProxy(port, f"/api/runs/{live}/events", after=1500, cuts=2)
    try:
        seen = list(Client(f"http://127.0.0.1:{proxy.port}", reconnect_delay=0.05).events(live))
        reference = list(c.events(live))
        check("resume of a live run cut twice: no duplicate, no gap",
              proxy.cut == 2 and [e.id for e in seen] == [e.id for e in reference] and
              [e.raw for e in seen] == [e.raw for e in reference] and isinstance(seen[-1], Done),
              (proxy.cut, [e.id for e in seen][:40]))
    finally:
        proxy.close()
    proxy = CuttingProxy(port, f"/api/runs/{run_id}/events", after=0, cuts=100)
    try:
        e = raises(lambda: list(Client(f"http://127.0.0.1:{proxy.port}", max_reconnects=2,
                                       reconnect_delay=0.01).events(run_id)), ConnectionFailed)
        check("a stream that never gets through raises ConnectionFailed after max_reconnects",
              isinstance(e, ConnectionFailed) and "2 reconnections" in str(e) and proxy.cut == 3 and
              f"/api/runs/{run_id}/events" in str(e), e)
    finally:
        proxy.close()


def labels_and_long_poll(c):
    """Run labels and the ?wait= long poll for real, once the server's document has them
    (issue 23); until then the stub in stubbed() stands in."""
    doc = c.openapi()
    listed = {p.get("name") for p in doc["paths"]["/api/runs"]["get"].get("parameters", [])}
    waits = {p.get("name") for p in doc["paths"]["/api/runs/{id}"]["get"].get("parameters", [])}
    if "label" in listed:
        tagged = [c.start_run(TINY, label="client-sweep") for _ in range(3)]
        other = c.start_run(TINY)
        for i in tagged + [other]:
            c.wait(i, timeout=120)
        before = len(c.sent)
        got = list(c.runs(label="client-sweep", limit=2))
        pages = [s for s in c.sent[before:] if s[1] == "/api/runs"]
        check("runs(label=) lists the labelled runs, page by page",
              sorted(r.id for r in got) == sorted(tagged) and all(r.label == "client-sweep" for r in got) and
              len(pages) == 2, [(r.id, r.label) for r in got])
        check("the label is on the run", c.run(tagged[0]).label == "client-sweep" and c.run(other).label is None)
    else:
        print("SKIP run labels against the server: its document has no ?label= yet (the stub checks them)")
    if "wait" in waits:
        live = c.start_run({**TINY, "trajectory": {"duration": 20.0}}, realtime_factor=25.0)
        before = len(c.sent)
        run = c.wait(live, timeout=60, poll=0.01)
        gets = [s for s in c.sent[before:] if s[1] == f"/api/runs/{live}"]
        check("wait holds one long poll until the run ends", run.status == "done" and len(gets) <= 2 and
              all("wait" in s[2] for s in gets), gets)
    else:
        print("SKIP the ?wait= long poll against the server: its document has none yet (the stub checks it)")


def studies(c, port):
    doc = {"base": {"controller": {"kind": "kanayama"}, "trajectory": {"duration": 20.0}},
           "trials": 12, "seed": 3, "variations": [{"field": "robot.mass", "uniform": [8.0, 12.0]}]}
    study_id = c.start_study(doc)
    got = list(c.study_events(study_id))
    trials_seen = [e for e in got if isinstance(e, TrialEvent)]
    check("study_events: a TrialEvent per trial, Done last",
          [t.trial for t in trials_seen] == list(range(12)) and isinstance(got[-1], Done) and
          got[-1].completed == 12 and [e.id for e in got] == list(range(1, len(got) + 1)), got[-1])
    proxy = CuttingProxy(port, f"/api/studies/{study_id}/events", after=2500)
    try:
        resumed = list(Client(f"http://127.0.0.1:{proxy.port}", reconnect_delay=0.05).study_events(study_id))
        check("study_events resume after a cut: no duplicate, no gap", proxy.cut == 1 and
              [e.raw for e in resumed] == [e.raw for e in got] and [e.id for e in resumed] == [e.id for e in got],
              [e.id for e in resumed])
    finally:
        proxy.close()
    study = c.wait_study(study_id, timeout=120)
    check("study / wait_study", study.status == "done" and study.completed == 12 and
          study.fields == ["robot.mass"] and study.summary["trials"] == 12, study)
    trials = c.trials(study_id)
    check("trials", [t.trial for t in trials] == list(range(12)) and
          all(8.0 <= t.values["robot.mass"] <= 12.0 and t.metrics.mse > 0 for t in trials), trials[:1])
    try:
        frame = cdnc_client.trials_frame(trials)
        check("trials_frame", len(frame) == 12 and {"trial", "robot.mass", "rms_position"} <= set(frame.columns),
              list(frame.columns))
    except ImportError as e:
        check("trials_frame says how to get pandas", "pip install pandas" in str(e), e)
    paths = c.study_paths(study_id)
    check("study_paths", sorted(paths) == list(range(12)) and 2 <= len(paths[0]) <= 150, list(paths)[:3])
    check("studies", study_id in [s.id for s in c.studies()])
    e = raises(lambda: c.cancel_study(study_id), Conflict)
    check("cancel_study of a done study raises Conflict", isinstance(e, Conflict), e)
    # long enough to be running when the cancel arrives (5000 trials of the whole 120 s path)
    big = c.start_study({**doc, "base": {"controller": {"kind": "kanayama"}}, "trials": 5000})
    check("cancel_study", c.cancel_study(big).status == "cancelled")


def errors(c):
    e = raises(lambda: c.simulate({"pso": {"particles": 0}, "weights": W_GENTLE}), ConfigError)
    check("a 400 raises ConfigError with .field and .message", isinstance(e, ConfigError) and
          e.field == "pso.particles" and "particles" in e.message and e.status == 400, e)
    e = raises(lambda: c.start_run({"controller": {"kind": "pid"}}), ConfigError)
    check("ConfigError names controller.kind", getattr(e, "field", None) == "controller.kind", e)
    e = raises(lambda: c.config("pid"), ConfigError)
    check("ConfigError names the query parameter kind", getattr(e, "field", None) == "kind", e)
    e = raises(lambda: c.run("999999"), NotFound)
    check("a 404 raises NotFound", isinstance(e, NotFound) and e.status == 404 and "999999" in e.message, e)
    check("NotFound for a study", isinstance(raises(lambda: c.study(999999), NotFound), NotFound))
    e = raises(lambda: c.run("../config"), ValueError)
    check("a malformed id is refused before any request", isinstance(e, ValueError), e)
    import socket
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        closed = s.getsockname()[1]
    url = f"http://127.0.0.1:{closed}"
    e = raises(lambda: Client(url).health(), ConnectionFailed)
    check("a connection failure raises ConnectionFailed naming the URL",
          isinstance(e, ConnectionFailed) and f"{url}/api/health" in str(e), e)


def busy():
    """--max-streams 1: a second event stream is 503 with Retry-After, retried, then Busy."""
    server = Server(SERVER, WEB, "--max-streams", "1", "--max-runs", "1", "--max-queued", "1")
    try:
        c = Client(f"http://127.0.0.1:{server.port}")
        live = c.start_run({**TINY, "trajectory": {"duration": 20.0}}, realtime_factor=10.0)
        holder = c.events(live)
        next(holder)  # the one stream the server allows is now open
        other = Client(f"http://127.0.0.1:{server.port}", retries=2, max_retry_wait=0.05)
        began = time.monotonic()
        e = raises(lambda: next(other.events(live)), Busy)
        # the server counts its answers: three 503s on the events route (the first and 2 retries)
        refused = re.search(r'cdnc_http_requests_total\{[^}]*route="/api/runs/\{id\}/events"[^}]*status="503"[^}]*\} (\d+)',
                            c.metrics())
        count = int(refused.group(1)) if refused else None
        check("a 503 with Retry-After is retried (capped wait), then raises Busy",
              isinstance(e, Busy) and e.retry_after == 5 and count == 3 and
              time.monotonic() - began < 3, (e, count))
        # the paced run has a slot of its own: a run at full speed holds the one worker
        blocker = c.start_run({"tuning": {"mode": "offline"}, "pso": {"particles": 100, "iterations": 3000}})
        deadline = time.monotonic() + 10
        while c.run(blocker).status != "running" and time.monotonic() < deadline:
            time.sleep(0.02)
        queued = c.start_run(TINY)  # waits behind the blocker: the queue is now full
        e = raises(lambda: Client(c.base_url, retries=0).start_run(TINY), Busy)
        check("a full queue raises Busy, with the server's Retry-After", isinstance(e, Busy) and
              e.retry_after == 5 and "queue" in e.message, e)
        c.cancel(queued)
        c.cancel(blocker)
        c.cancel(live)
        holder.close()
    finally:
        server.stop()


def stubbed():
    """What today's server does not do yet: a token, labels, the ?wait= long poll, 503 then 200."""
    polls = {"n": 0}
    mode = {"wait": "refuse"}
    busy_left = {"n": 2}

    def handle(method, path, query, headers, body):
        if path == "/api/health":
            return 200, {}, {"status": "ok", "version": "stub"}
        if path == "/api/busy":
            if busy_left["n"] > 0:
                busy_left["n"] -= 1
                return 503, {"Retry-After": "0"}, {"error": "queue full", "field": None}
            return 200, {}, {"status": "ok", "version": "stub"}
        if path == "/api/private":
            return 401, {"WWW-Authenticate": "Bearer"}, {"error": "a bearer token is required", "field": "Authorization"}
        if path == "/api/readonly":
            return 403, {}, {"error": "a read-only token cannot start runs", "field": "Authorization"}
        if path == "/api/boom":
            return 500, {}, {"error": "internal error", "field": None}
        if path == "/api/runs" and method == "POST":
            return 201, {}, {"id": "1", "status": "queued"}
        if path == "/api/runs" and method == "GET":
            page = int(query.get("before", "0") or 0)
            return 200, {}, {"runs": [{"id": "2" if not page else "1", "status": "done", "progress": 1,
                                       "mse": None, "created": None, "label": query.get("label")}],
                             "next_before": "2" if not page else None}
        if path == "/api/runs/1":
            polls["n"] += 1
            if "wait" in query and mode["wait"] == "refuse":
                return 400, {}, {"error": "unknown query parameter wait", "field": "wait"}
            if "wait" in query and mode["wait"] == "honour":
                time.sleep(0.2)  # the long poll holds the answer until the run ends
                return 200, {}, {"id": "1", "status": "done", "progress": 1}
            final = polls["n"] >= 3
            return 200, {}, {"id": "1", "status": "done" if final else "running", "progress": 0.5}
        return 404, {}, {"error": "no route", "field": None}

    stub = Stub(handle)
    try:
        Client(stub.url, token="s3cret").health()
        check("token= is sent as Authorization: Bearer", stub.seen[-1][3].get("Authorization") == "Bearer s3cret")
        os.environ["CDNC_TOKEN"] = "from-env"
        try:
            Client(stub.url).health()
            check("CDNC_TOKEN is sent when no token is given", stub.seen[-1][3].get("Authorization") == "Bearer from-env")
        finally:
            del os.environ["CDNC_TOKEN"]
        Client(stub.url).health()
        check("no Authorization header without a token", "Authorization" not in stub.seen[-1][3])
        saved = {k: os.environ.pop(k, None) for k in ("http_proxy", "HTTP_PROXY", "no_proxy", "NO_PROXY")}
        os.environ["http_proxy"] = "http://127.0.0.1:9"  # nothing listens there
        try:
            ok = Client(stub.url).health()["version"] == "stub"
        except Exception as e:  # noqa: BLE001
            ok = e
        finally:
            os.environ.pop("http_proxy")
            os.environ.update({k: v for k, v in saved.items() if v is not None})
        check("a server on 127.0.0.1 is reached directly whatever http_proxy says", ok is True, ok)

        c = Client(stub.url)
        c.start_run(TINY, label="sweep-1")
        check("start_run(label=) sends the label", stub.seen[-1][4].get("label") == "sweep-1", stub.seen[-1][4])
        c.start_run(TINY)
        check("start_run() without a label sends none", "label" not in stub.seen[-1][4])
        listed = [r.label for r in c.runs(label="sweep-1")]
        check("runs(label=) passes it to every page", listed == ["sweep-1", "sweep-1"] and
              all(s[2].get("label") == "sweep-1" for s in stub.seen[-2:]), stub.seen[-2:])

        polls["n"], mode["wait"] = 0, "refuse"
        start = len(stub.seen)
        run = c.wait("1", poll=0.01, timeout=10)
        queries = [s[2] for s in stub.seen[start:]]
        check("wait falls back to polling when ?wait= is refused", run.status == "done" and
              "wait" in queries[0] and all("wait" not in q for q in queries[1:]), queries)
        polls["n"], mode["wait"] = 0, "ignore"
        start = len(stub.seen)
        began = time.monotonic()
        run = Client(stub.url).wait("1", poll=0.1, timeout=10)
        check("wait sleeps between polls when ?wait= is answered at once", run.status == "done" and
              len(stub.seen) - start == 3 and time.monotonic() - began >= 0.2, len(stub.seen) - start)
        polls["n"], mode["wait"] = 0, "honour"
        start = len(stub.seen)
        run = Client(stub.url).wait("1", timeout=10)
        check("wait uses ?wait= when the server holds the answer", run.status == "done" and
              len(stub.seen) - start == 1 and int(stub.seen[-1][2]["wait"]) >= 1, stub.seen[start:])

        r = RecordingClient(stub.url, retries=3)
        doc = r._json("GET", "/api/busy")
        check("a 503 is retried after Retry-After and then succeeds", doc["status"] == "ok" and len(r.sent) == 1 and
              len([s for s in stub.seen if s[1] == "/api/busy"]) == 3)
        busy_left["n"] = 10
        e = raises(lambda: Client(stub.url, retries=2)._json("GET", "/api/busy"), Busy)
        check("Busy after the retries", isinstance(e, Busy) and e.retry_after == 0 and
              len([s for s in stub.seen if s[1] == "/api/busy"]) == 6, e)
        e = raises(lambda: Client(stub.url)._json("GET", "/api/private"), cdnc_client.Unauthorized)
        check("a 401 raises Unauthorized", isinstance(e, cdnc_client.Unauthorized) and e.status == 401, e)
        e = raises(lambda: Client(stub.url)._json("GET", "/api/readonly"), cdnc_client.Forbidden)
        check("a 403 raises Forbidden, not Unauthorized", isinstance(e, cdnc_client.Forbidden) and
              not isinstance(e, cdnc_client.Unauthorized) and e.status == 403, e)
        e = raises(lambda: Client(stub.url)._json("GET", "/api/boom"), cdnc_client.ApiError)
        check("a 500 raises ApiError, not swallowed", type(e) is cdnc_client.ApiError and e.status == 500, e)
    finally:
        stub.close()


def typed(c, port):
    """The client models what the server sends: every event type of a run of each kind and of a
    study is a class of its own whose fields hold every key of its data, and every property of
    the OpenAPI schemas the client parses is a field of its class; ConfigError.errors,
    config(trajectory=), the preview's column order and the study's request and warnings."""
    import dataclasses
    seen = {}  # event type -> set of data keys
    online = {"pso": {"particles": 3, "iterations": 2}, "trajectory": {"duration": 2.0},
              "tuning": {"horizon": 3, "warmup_iterations": 2}}
    runs = [c.start_run(online), c.start_run(TINY),
            c.start_run({"controller": {"kind": "mpc"}, "tuning": {"mode": "offline"},
                         "pso": {"particles": 2, "iterations": 1}, "trajectory": {"duration": 2.0}})]
    for run_id in runs:
        for e in c.events(run_id):
            seen.setdefault(e.type, set()).update(e.raw if hasattr(e, "raw") else {})
            check_generic = type(e) is cdnc_client.Event
            if check_generic:
                seen.setdefault("<generic>", set()).add(e.type)
    study_id = c.start_study({"run": runs[1], "trials": 2,
                              "variations": [{"field": "robot.mass", "uniform": [9, 11]}]})
    for e in c.study_events(study_id):
        seen.setdefault(e.type, set()).update(e.raw if hasattr(e, "raw") else {})
    unknown = sorted(t for t in seen if t not in cdnc_client.EVENT_TYPES)
    check("every event type the server sends has a class (none arrives as a generic Event)", not unknown, unknown)
    unmodelled = {t: sorted(keys - {f.name for f in dataclasses.fields(cdnc_client.EVENT_TYPES[t])})
                  for t, keys in seen.items() if t in cdnc_client.EVENT_TYPES}
    unmodelled = {t: k for t, k in unmodelled.items() if k}
    check("every field of every event is a field of its class", not unmodelled, unmodelled)
    check("plan and prediction events arrive typed",
          {"plan", "prediction", "sample", "status", "done", "trial"} <= set(seen), sorted(seen))

    schemas = c.openapi()["components"]["schemas"]
    classes = {"RunDetail": cdnc_client.Run, "RunSummary": cdnc_client.Run,
               "StudyDetail": cdnc_client.Study, "StudyEntry": cdnc_client.Study,
               "TuningResult": cdnc_client.Result, "SimulationResult": cdnc_client.Result,
               "Metrics": cdnc_client.Metrics, "TrialLine": cdnc_client.Trial,
               "Plan": cdnc_client.Plan, "Prediction": cdnc_client.Prediction,
               "PathPreview": cdnc_client.PathPreview}
    controller = schemas["Controllers"]["properties"]["controllers"]["items"]
    missing = {}
    for name, cls in classes.items():
        names = {f.name for f in dataclasses.fields(cls)}
        absent = sorted(set(schemas[name].get("properties", {})) - names)
        if absent:
            missing[name] = absent
    controller_fields = {f.name for f in dataclasses.fields(cdnc_client.Controller)}
    absent = sorted(set(controller.get("properties", {})) - controller_fields)
    if absent:
        missing["Controllers.controllers[]"] = absent
    error_fields = set(schemas["Error"]["properties"]) - {"error", "field", "errors", "status"}
    if error_fields:
        missing["Error"] = sorted(error_fields)
    check("every property of the OpenAPI schemas the client parses is a field of its class", not missing, missing)
    plain = set(schemas) - set(classes) - {"Controllers", "Error"}
    check("the schemas without a class are the ones the client leaves as dicts", plain <= {
        "Config", "ConfigFields", "RunRequest", "SimulateRequest", "RunStatus", "Sample", "Samples",
        "Iterations", "RunList", "SwarmRecord", "Swarm", "StudyRequest", "StudySummary", "StudyList",
        "Path", "Warning", "Warnings", "OptimizerRequest", "OptimizerComparison", "OptimizerRun",
        "OptimizerSummary"}, sorted(plain))

    e = raises(lambda: c.start_run({"pso": {"particles": 0, "iterations": -1}}), ConfigError)
    check("ConfigError.errors lists every invalid field", isinstance(e, ConfigError) and
          [x["field"] for x in e.errors] == ["pso.particles", "pso.iterations"], getattr(e, "errors", e))
    circle = c.config(trajectory="circle")
    check("config(trajectory=)", circle["trajectory"]["kind"] == "circle", circle.get("trajectory"))
    preview = c.preview_path({"kind": "circle"})
    check("the preview's columns come in the server's documented order",
          tuple(preview.samples.names) == cdnc_client.PREVIEW_COLUMNS, preview.samples.names)
    run = c.wait(runs[0], timeout=60)
    check("Run.warnings and Done.warnings are there", run.warnings == [] and
          next(e for e in c.events(runs[0]) if e.type == "done").warnings == [], run.warnings)
    study = c.wait_study(c.start_study({"run": runs[0], "trials": 1, "tune": False}), timeout=120)
    check("a study of an on-line run with tune false carries a warning", study.warnings and
          study.warnings[0]["field"] == "tune", study.warnings)
    tuned = c.wait_study(c.start_study({"run": runs[0], "trials": 1}), timeout=120)
    check("a study of an on-line run re-tunes by default", tuned.tune is True and tuned.warnings == [],
          (tuned.tune, tuned.warnings))
    again = c.wait_study(c.start_study(tuned.request), timeout=120)
    check("Study.request posted again gives the same trials",
          [t.raw for t in c.trials(again.id)] == [t.raw for t in c.trials(tuned.id)])


def resumed_done(c):
    """Resuming a finished run at or after its last id answers its done again: the client ends
    cleanly with it (no retries, no ConnectionFailed)."""
    run_id = c.start_run(TINY)
    events = list(c.events(run_id))
    last = events[-1].id
    for cursor in (last, last + 1, last + 100):
        began = time.monotonic()
        got = list(c.events(run_id, last_event_id=cursor))
        check(f"events(last_event_id={cursor - last:+d} past the done) yields the done and ends",
              len(got) == 1 and isinstance(got[0], Done) and got[0].status == "done" and
              time.monotonic() - began < 5, got)


def crash():
    """kill -9 mid-run, a restart on the same data directory, and a client that resumes from the
    last id it read: it gets the interrupted status and done, ids above that one, and ends."""
    import tempfile
    with tempfile.TemporaryDirectory() as data:
        server = Server(SERVER, WEB, "--data-dir", data)
        try:
            c = Client(f"http://127.0.0.1:{server.port}")
            run_id = c.start_run({"trajectory": {"duration": 60.0}, "pso": {"particles": 2, "iterations": 1},
                                  "tuning": {"horizon": 2, "warmup_iterations": 2}}, realtime_factor=20.0)
            last = None
            for e in c.events(run_id):
                last = e.id
                if e.type == "sample" and e.raw.get("t", 0) >= 2.0:
                    break
            server.process.kill()  # SIGKILL: no chance to store what is in memory
            server.process.wait()
        finally:
            server.stop()
        again = Server(SERVER, WEB, "--data-dir", data)
        try:
            began = time.monotonic()
            got = list(Client(f"http://127.0.0.1:{again.port}", max_reconnects=1).events(run_id, last_event_id=last))
            check("after kill -9 a resumed client gets interrupted and done, ids above its last, and ends",
                  len(got) >= 2 and isinstance(got[-1], Done) and got[-1].status == "interrupted" and
                  got[-2].type == "status" and all(e.id > last for e in got) and
                  time.monotonic() - began < 5, [(e.id, e.type) for e in got] + [last])
        finally:
            again.stop()


def coverage(c):
    """Every operation of the server's OpenAPI document has a client method that called it."""
    doc = c.openapi()
    patterns = []
    for path, item in doc["paths"].items():
        for method, op in item.items():
            if method == "parameters":
                continue
            regex = "^" + re.sub(r"\\\{[^}]+\\\}", "[^/]+", re.escape(path)) + "$"
            patterns.append((op["operationId"], method.upper(), re.compile(regex)))
    called = {op for op, m, rx in patterns for (sm, sp, _, _) in c.sent if sm == m and rx.match(sp)}
    missing = [op for op, _, _ in patterns if op not in cdnc_client.OPERATIONS and op not in cdnc_client.LEFT_OUT]
    check("every OpenAPI operation has a client method or is listed as left out", not missing, missing)
    absent = [name for name in cdnc_client.OPERATIONS.values() if not callable(getattr(Client, name, None))]
    check("every method OPERATIONS names exists", not absent, absent)
    stale = [op for op in list(cdnc_client.OPERATIONS) + list(cdnc_client.LEFT_OUT)
             if op not in {p[0] for p in patterns}]
    check("OPERATIONS and LEFT_OUT name only operations of the document", not stale, stale)
    untested = [op for op, _, _ in patterns if op in cdnc_client.OPERATIONS and op not in called]
    check("every client method was called against the server in this check", not untested, untested)


def main():
    installed()
    server = Server(SERVER, WEB)
    try:
        c = RecordingClient(f"http://127.0.0.1:{server.port}", token="ignored-by-todays-server")
        for group in (service, golden, runs, paging, compare, errors, labels_and_long_poll):
            section(group.__name__, lambda group=group: group(c))
        section("studies", lambda: studies(c, server.port))
        section("events", lambda: events(c, server.port))
        section("busy", busy)
        section("stubbed", stubbed)
        section("typed", lambda: typed(c, server.port))
        section("resumed_done", lambda: resumed_done(c))
        section("crash", crash)
        section("coverage", lambda: coverage(c))
    finally:
        server.stop()
    print(f"{failures} failure(s)")
    sys.exit(1 if failures else 0)


if __name__ == "__main__":
    main()
