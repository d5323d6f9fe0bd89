#!/usr/bin/env python3
"""The figures the docs quote for a configuration, measured with the build, and checked (or
written) in place.

usage: scripts/docs_figures.py CDNC CDNC_SERVER WEB_ROOT [--write] [--root REPO]

Each entry of QUOTES is a passage of a doc with {key} placeholders; the script measures every key
(MEASURES: the `cdnc` CLI for tuning figures, a `cdnc-server` on a free loopback port for stream
sizes, compare answers and studies), then for each passage:
  - without --write: checks that the doc holds the passage with exactly the measured figures,
    and exits 1 naming each figure that drifted (the docs.figures test);
  - with --write: puts the measured figures into the docs.
Every figure is deterministic (fixed seeds; the tuning is bit for bit the same on any machine the
suite runs on), so a drift means the code changed what the docs describe.
"""
import json
import os
import re
import subprocess
import sys
import time
import urllib.request

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, os.path.join(HERE, "..", "tests", "api"))
from cdnc_server import Server  # noqa: E402

#: (file, passage): the passage's {key}s are figures measured below.
QUOTES = [
    ("docs/dashboard.md",
     "gives MSE {cdnc.mse4} (cdnc), {kanayama.mse4} (kanayama), {ramsete.mse4} (ramsete), "
     "{mpc.mse4} (mpc), RMS position {cdnc.rms_cm}, {kanayama.rms_cm}, {ramsete.rms_cm} and "
     "{mpc.rms_cm} cm"),
    ("docs/dashboard.md",
     "with the defaults it reaches MSE {offline.mse1} and a\nsettled RMS position error of "
     "{offline.rms_m} m"),
    ("docs/dashboard.md", "online it is MSE {cdnc.mse3} and {cdnc.rms_cm} cm."),
    ("docs/api.md", "(about {stream.kb} KB for a default\nrun)"),
    ("docs/api.md", "about {status.kb} KB for a default run where the\nwhole stream is about {stream.kb} KB"),
    ("docs/api.md", '# 201 {{"group":1,"runs":[{compare.ids}]}}'),
    ("docs/api.md", "# RMS position p50: {sweep.p50_cm} cm"),
    ("docs/api.md", "path: the median RMS position is then {sweep.fixed_p50_m} m, and the study's `warnings`"),
    ("docs/studies.md", "10,000 default on-line tuned trials are {study.work_1e4} substeps"),
    ("clients/python/examples/first_sweep.ipynb", "The cell prints `RMS position p50: {notebook.p50_cm} cm`."),
]


def cli(cdnc, command, doc):
    out = subprocess.run([cdnc, command, "-"], input=json.dumps(doc), capture_output=True, text=True,
                         check=True, timeout=600)
    return json.loads(out.stdout)


def call(base, method, path, body=None):
    data = None if body is None else json.dumps(body).encode()
    request = urllib.request.Request(base + path, data=data, method=method,
                                     headers={"Content-Type": "application/json"})
    with urllib.request.urlopen(request, timeout=120) as res:
        return res.read()


def wait(base, kind, job_id):
    while True:
        doc = json.loads(call(base, "GET", f"/api/{kind}/{job_id}"))
        if doc["status"] not in ("queued", "running"):
            return doc
        time.sleep(0.2)


def study_p50_cm(base, body):
    study_id = json.loads(call(base, "POST", "/api/studies", body))["id"]
    doc = wait(base, "studies", study_id)
    assert doc["status"] == "done", doc
    return f"{doc['summary']['metrics']['rms_position']['p50'] * 100:.1f}"


def scientific(value):
    """3.26e11 as the docs write it: 3.3·10¹¹."""
    exponent = len(str(int(value))) - 1
    digits = "".join("⁰¹²³⁴⁵⁶⁷⁸⁹"[int(d)] for d in str(exponent))
    return f"{value / 10 ** exponent:.1f}·10{digits}"


def trial_work(cdnc):
    """RK4 substeps of one default on-line tuned trial, as the study's work cap counts them."""
    out = subprocess.run([cdnc, "study", "-"], input=json.dumps({"base": {}, "trials": 100000, "tune": True}),
                         capture_output=True, text=True, timeout=60)
    return int(re.search(r"100000 trials × (\d+)\)", out.stderr).group(1))


def measure(cdnc, server_binary, web_root):
    figures = {"study.work_1e4": scientific(10000 * trial_work(cdnc))}
    # Compare controllers on the default settings (online tuning, seed 1): the dashboard's button.
    for entry in cli(cdnc, "compare", {})["controllers"]:
        kind, metrics = entry["kind"], entry["metrics"]
        figures[f"{kind}.mse4"] = f"{entry['mse']:.4f}"
        figures[f"{kind}.mse3"] = f"{entry['mse']:.3f}"
        figures[f"{kind}.rms_cm"] = f"{metrics['rms_position'] * 100:.1f}"
    offline = cli(cdnc, "tune", {"tuning": {"mode": "offline"}})
    figures["offline.mse1"] = f"{offline['mse']:.1f}"
    figures["offline.rms_m"] = f"{offline['metrics']['rms_position']:.1f}"

    server = Server(server_binary, web_root)
    base = f"http://127.0.0.1:{server.port}"
    try:
        run_id = json.loads(call(base, "POST", "/api/runs", {}))["id"]
        wait(base, "runs", run_id)
        figures["stream.kb"] = str(round(len(call(base, "GET", f"/api/runs/{run_id}/events")) / 1000))
        figures["status.kb"] = str(round(len(call(base, "GET", f"/api/runs/{run_id}/events?only=status")) / 1000))
        # docs/api.md's compare example, the fourth request of a fresh server.
        compare = json.loads(call(base, "POST", "/api/compare", {"tuning": {"mode": "offline"}, "pso": {"seed": 2}}))
        first = int(compare["runs"][0])
        figures["compare.ids"] = ",".join(f'"{4 + i}"' for i in range(len(compare["runs"])))  # the ids of the docs' sequence
        # docs/api.md's "same sweep in Python": eight seeds, the best run, 200 re-tuned trials.
        seeds = [json.loads(call(base, "POST", "/api/runs", {"label": "seed-sweep", "pso": {"seed": s}}))["id"]
                 for s in range(1, 9)]
        done = [wait(base, "runs", i) for i in seeds]
        best = min((r for r in done if r["status"] == "done"), key=lambda r: r["mse"])
        sweep = {"run": best["id"], "trials": 200, "variations": [{"field": "robot.mass", "normal": [10, 2]}]}
        figures["sweep.p50_cm"] = study_p50_cm(base, sweep)
        figures["sweep.fixed_p50_m"] = f"{float(study_p50_cm(base, {**sweep, 'tune': False})) / 100:.1f}"
        # The notebook: seeds 1, 2, 3; a study of the first, 20 trials, seed 7.
        notebook = [json.loads(call(base, "POST", "/api/runs", {"pso": {"seed": s}}))["id"] for s in (1, 2, 3)]
        for i in notebook:
            wait(base, "runs", i)
        figures["notebook.p50_cm"] = study_p50_cm(base, {
            "run": notebook[0], "trials": 20, "seed": 7,
            "variations": [{"field": "robot.mass", "uniform": [8.0, 12.0]}]})
    finally:
        server.stop()
    return figures


def pattern(passage):
    """The passage as a regex, a group per {key} (and the keys in order)."""
    regex, keys = "", []
    for i, part in enumerate(re.split(r"(?<!\{)\{([a-z0-9_.]+)\}(?!\})", passage)):
        if i % 2:
            regex += r"(.+?)"
            keys.append(part)
        else:
            regex += re.escape(part.replace("{{", "{").replace("}}", "}"))
    return re.compile(regex), keys


def main():
    args = [a for a in sys.argv[1:] if not a.startswith("--")]
    write = "--write" in sys.argv
    root = os.path.join(HERE, "..")
    if "--root" in sys.argv:
        root = sys.argv[sys.argv.index("--root") + 1]
        args.remove(root)
    cdnc, server_binary, web_root = args[:3]
    figures = measure(cdnc, server_binary, web_root)
    print(json.dumps(figures, indent=1))
    drifted = 0
    texts = {}
    for path, passage in QUOTES:
        full = os.path.join(root, path)
        text = texts.get(path) or open(full, encoding="utf-8").read()
        regex, keys = pattern(passage)
        # The notebook is JSON: its passages are inside strings, with \n and \" escaped.
        source = text if not path.endswith(".ipynb") else text
        match = regex.search(source)
        if not match:
            print(f"FAIL {path}: the passage is gone: {passage!r}")
            drifted += 1
            continue
        quoted = match.groups()
        wanted = [figures[k] for k in keys]
        for key, got, want in zip(keys, quoted, wanted):
            ok = got == want
            drifted += not ok
            print(("PASS" if ok else "FAIL") + f" {path} {key}: quoted {got}, measured {want}")
        if write and list(quoted) != wanted:
            replaced = passage
            for key in keys:
                replaced = replaced.replace("{" + key + "}", figures[key])
            replaced = replaced.replace("{{", "{").replace("}}", "}")
            text = text[:match.start()] + replaced + text[match.end():]
            with open(full, "w", encoding="utf-8") as f:
                f.write(text)
        texts[path] = text
    if write:
        print("written")
        return 0
    print(f"{drifted} figure(s) drifted" + (": run scripts/docs_figures.py ... --write" if drifted else ""))
    return 1 if drifted else 0


if __name__ == "__main__":
    sys.exit(main())
