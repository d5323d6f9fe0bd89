"""End-to-end checks of the cdnc command line: output documents, exit status 2 with a message
naming the field for bad input, and byte-identical tuning output for any thread count."""
import json
import subprocess
import sys

CDNC = sys.argv[1]
failures = 0


def run(args, stdin=""):
    return subprocess.run([CDNC, *args], input=stdin, capture_output=True, text=True, timeout=120)


def check(name, ok, detail=""):
    global failures
    print(("PASS " if ok else "FAIL ") + name + ("" if ok else ": " + detail))
    failures += 0 if ok else 1


COLUMNS = ("t x y theta v omega wheel_right wheel_left tau_right tau_left x_ref y_ref theta_ref "
           "e_x e_y e_theta cost").split()

out = run(["simulate", "-"], json.dumps({"weights": [0.1] * 17}))
doc = json.loads(out.stdout)
check("simulate prints the 17 columns and the MSE", out.returncode == 0 and list(doc["samples"]) == sorted(COLUMNS)
      and all(len(doc["samples"][c]) == 300 for c in COLUMNS) and isinstance(doc["mse"], float), out.stderr)

small = {"trajectory": {"duration": 6}, "pso": {"particles": 6, "iterations": 3, "seed": 5},
         "tuning": {"horizon": 4, "warmup_iterations": 6}}
for mode in ("online", "offline"):
    config = json.dumps({**small, "tuning": {**small["tuning"], "mode": mode}})
    outputs = [run(["tune", *threads, "-"], config) for threads in ([], ["--threads", "1"], ["--threads", "2"])]
    check(f"tune {mode} exits 0", all(o.returncode == 0 for o in outputs), outputs[0].stderr)
    check(f"tune {mode} output is byte-identical for default, 1 and 2 threads",
          len({o.stdout for o in outputs}) == 1)
    doc = json.loads(outputs[0].stdout)
    check(f"tune {mode} document has samples, iterations, weights, mse",
          set(doc) >= {"samples", "iterations", "weights", "mse"} and len(doc["weights"]) == 17
          and len(doc["iterations"]["iteration"]) == len(doc["iterations"]["best_mse"]) > 0)

BAD = [
    (["tune", "-"], {"pso": {"particles": 0}}, "pso.particles must be between 1 and 1000, got 0"),
    (["tune", "-"], {"robot": {"mas": 10}}, "unknown field robot.mas"),
    (["tune", "-"], {"trajectory": {"kind": "spiral"}}, "trajectory.kind must be one of"),
    (["tune", "-"], {"robot": {"mass": "heavy"}}, "robot.mass must be a number"),
    (["simulate", "-"], {"weights": [1, 2, 3]}, "weights must be an array of 17 numbers"),
    (["simulate", "-"], {"torques": [[0, 0]] * 301}, "torques must have at most 300 pairs"),
    (["simulate", "-"], {}, "give either weights"),
    (["tune", "--threads", "0", "-"], {}, "--threads must be an integer"),
    (["simulate", "/nonexistent.json"], None, "cannot read /nonexistent.json"),
    (["frobnicate"], None, "unknown command"),
]
for args, body, message in BAD:
    out = run(args, json.dumps(body) if body is not None else "")
    check(f"{' '.join(args)} {json.dumps(body)[:40] if body is not None else ''} -> exit 2, '{message}'",
          out.returncode == 2 and message in out.stderr and out.stdout == "",
          f"exit {out.returncode}, stderr {out.stderr[:200]!r}")
out = run(["simulate", "-"], "{\"weights\": [1, 2")
check("malformed JSON -> exit 2", out.returncode == 2 and "malformed JSON" in out.stderr, out.stderr)

sys.exit(1 if failures else 0)
