"""End-to-end checks of the cdnc command line: output documents, exit status 2 with a message
naming the field for bad input, and byte-identical tuning output for any thread count."""
import json
import os
import sys

sys.dont_write_bytecode = True  # keep the source tree clean
sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from harness import CDNC, check, finish, run  # noqa: E402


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
    swarm = doc.get("swarm", {})
    index = "t" if mode == "online" else "iteration"
    keys = {index, "best_fitness", "mean_fitness", "worst_fitness", "diversity", "best_weights"}
    rows = len(doc["samples"]["t"]) if mode == "online" else len(doc["iterations"]["iteration"])
    check(f"tune {mode} swarm has {sorted(keys)}, one entry per {'sample' if mode == 'online' else 'iteration'}",
          set(swarm) == keys and all(len(swarm[k]) == rows for k in keys), sorted(swarm))
    if set(swarm) == keys:
        check(f"tune {mode} swarm: best ≤ mean ≤ worst, diversity ≥ 0, 17 best weights in the box, the last the result's",
              all(b <= m <= w for b, m, w in zip(swarm["best_fitness"], swarm["mean_fitness"], swarm["worst_fitness"]))
              and all(d >= 0 for d in swarm["diversity"])
              and all(len(w) == 17 and all(-3 <= x <= 3 for x in w[:15]) for w in swarm["best_weights"])
              and swarm["best_weights"][-1] == doc["weights"])
        check(f"tune {mode} swarm index is " + ("t of each sample" if mode == "online" else "1, 2, 3 …"),
              swarm[index] == (doc["samples"]["t"] if mode == "online" else doc["iterations"]["iteration"]))

BAD = [
    (["tune", "-"], {"pso": {"particles": 0}}, "pso.particles must be between 1 and 1000, got 0"),
    (["tune", "-"], {"robot": {"mas": 10}}, "unknown field robot.mas"),
    (["tune", "-"], {"trajectory": {"kind": "spiral"}}, "trajectory.kind must be one of"),
    (["tune", "-"], {"robot": {"mass": "heavy"}}, "robot.mass must be a number"),
    (["simulate", "-"], {"weights": [1, 2, 3]}, "weights must have 17 values for controller.kind cdnc, got 3"),
    (["simulate", "-"], {"controller": {"kind": "kanayama"}, "weights": [0.1] * 17},
     "weights must have 5 values for controller.kind kanayama, got 17"),
    (["tune", "-"], {"pso": {"lower": [0] * 5}, "controller": {"kind": "ramsete"}},
     "pso.lower must have 4 values for controller.kind ramsete, got 5"),
    (["tune", "-"], {"controller": {"kind": "pid"}}, 'controller.kind must be one of "cdnc", "kanayama", "ramsete", "mpc"'),
    (["tune", "-"], {"controller": {"kind": "mpc"}, "tuning": {"mode": "online"}},
     "tuning.mode must be offline for controller.kind mpc"),
    (["simulate", "-"], {"controller": {"kind": "mpc", "mpc": {"discount": 0}}}, "controller.mpc.discount must be"),
    (["simulate", "-"], {"controller": {"kind": "mpc"}, "weights": [1, 1, 1, 1, 20000]},
     "weights[4] (q_T) must be between 0 and 10000"),
    (["tune", "-"], {"scorecard": {"settle_time": -1}}, "scorecard.settle_time must be between 0 and 1000000"),
    (["tune", "-"], {"tuning": {"terminal_weight": -1}}, "tuning.terminal_weight must be between 0 and 1000000, got -1"),
    (["compare", "-"], {"weights": [1, 4, 2, 2.5, 2.5]}, "weights cannot be given to compare"),
    (["compare", "-"], {"pso": {"lower": [0] * 17}}, "pso.lower cannot be given to compare"),
    (["compare", "-"], {"pso": {"upper": [1] * 5}}, "pso.upper cannot be given to compare"),
    (["compare", "-"], {"controller": {"kind": "ramsete"}}, "controller.kind cannot be given to compare"),
    (["compare", "-"], {"pso": {"particles": 0}}, "pso.particles must be between 1 and 1000, got 0"),
    (["compare"], None, "compare needs FILE or -"),
    (["config", "--kind", "pid"], None, "--kind must be one of"),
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

METRICS = {"mse", "rms_position", "max_position", "rms_heading", "iae_position", "effort", "saturated",
           "wheel_limited"}

for kind, mse in (("kanayama", 0.4010), ("ramsete", 0.3177)):
    out = run(["simulate", "-"], json.dumps({"controller": {"kind": kind}}))
    doc = json.loads(out.stdout) if out.returncode == 0 else {}
    check(f"simulate {kind} with its textbook gains gives BASELINES.md's mse {mse}",
          out.returncode == 0 and abs(doc["mse"] - mse) < 1e-4 and set(doc["metrics"]) == METRICS
          and doc["metrics"]["mse"] == doc["mse"], out.stderr + str(doc.get("mse")))

for kind, count in (("cdnc", 17), ("kanayama", 5), ("ramsete", 4), ("mpc", 5)):
    out = run(["config", "--kind", kind])
    doc = json.loads(out.stdout) if out.returncode == 0 else {}
    check(f"config --kind {kind} has the kind and a box of {count}",
          out.returncode == 0 and doc["controller"]["kind"] == kind and len(doc["pso"]["lower"]) == count
          and len(doc["pso"]["upper"]) == count and doc["scorecard"]["settle_time"] == 10, out.stderr)

for mode in ("online", "offline"):
    config = json.dumps({**small, "tuning": {**small["tuning"], "mode": mode}, "controller": {"kind": "kanayama"}})
    outputs = [run(["tune", *threads, "-"], config) for threads in ([], ["--threads", "1"], ["--threads", "2"])]
    doc = json.loads(outputs[0].stdout) if outputs[0].returncode == 0 else {}
    check(f"tune kanayama {mode}: kind, 5 weights, metrics; byte-identical for any threads",
          all(o.returncode == 0 for o in outputs) and len({o.stdout for o in outputs}) == 1
          and doc["kind"] == "kanayama" and len(doc["weights"]) == 5 and set(doc["metrics"]) == METRICS,
          outputs[0].stderr)

# Every SIMD path this CPU runs gives the bytes of the scalar path (cpu flags from /proc/cpuinfo).
flags = set()
try:
    with open("/proc/cpuinfo") as cpuinfo:
        flags = set(next(line for line in cpuinfo if line.startswith("flags")).split(":")[1].split())
except (OSError, StopIteration):
    pass
paths = ["scalar", "sse2", "auto"] + (["avx2"] if "avx2" in flags else []) + (
    ["avx512"] if {"avx512f", "avx512vl"} <= flags else [])
for kind in ("cdnc", "kanayama"):
    config = json.dumps({**small, "controller": {"kind": kind}, "tuning": {**small["tuning"], "horizon": 6}})
    outputs = {p: run(["tune", "--simd", p, "--threads", t, "-"], config) for p in paths for t in ("1", "2")}
    check(f"tune {kind} online is byte-identical on SIMD paths {', '.join(paths)} with 1 and 2 threads",
          all(o.returncode == 0 for o in outputs.values()) and len({o.stdout for o in outputs.values()}) == 1,
          next(iter(outputs.values())).stderr)
out = run(["tune", "--simd", "neon", "-"], "{}")
check("tune --simd neon -> exit 2 naming the paths", out.returncode == 2
      and "--simd must be auto, scalar, sse2, avx2 or avx512, got neon" in out.stderr, out.stderr)
if "avx512f" not in flags:
    out = run(["tune", "--simd", "avx512", "-"], "{}")
    check("tune --simd avx512 on a CPU without it -> exit 2", out.returncode == 2 and "does not support" in out.stderr)

compare_config = json.dumps({**small, "tuning": {**small["tuning"], "mode": "offline"}})
outputs = [run(["compare", *threads, "-"], compare_config) for threads in ([], ["--threads", "1"], ["--threads", "2"])]
check("compare exits 0 and is byte-identical for default, 1 and 2 threads",
      all(o.returncode == 0 for o in outputs) and len({o.stdout for o in outputs}) == 1, outputs[0].stderr)
doc = json.loads(outputs[0].stdout) if outputs[0].returncode == 0 else {"controllers": []}
entries = doc["controllers"]
check("compare lists cdnc, kanayama, ramsete, mpc with weights of their lengths and metrics",
      [e["kind"] for e in entries] == ["cdnc", "kanayama", "ramsete", "mpc"]
      and [len(e["weights"]) for e in entries] == [17, 5, 4, 5]
      and all(set(e["metrics"]) == METRICS and e["metrics"]["mse"] == e["mse"] for e in entries), str(doc)[:300])
# Each entry is what `tune` gives for that kind on the same configuration.
for entry in entries:
    one = run(["tune", "-"], json.dumps({**json.loads(compare_config), "controller": {"kind": entry["kind"]}}))
    tuned = json.loads(one.stdout) if one.returncode == 0 else {}
    check(f"compare's {entry['kind']} entry equals tune with controller.kind {entry['kind']}",
          one.returncode == 0 and tuned["weights"] == entry["weights"] and tuned["mse"] == entry["mse"]
          and tuned["metrics"] == entry["metrics"], one.stderr)

# controller.kind mpc (issue 20): simulate with its default weights and plans, tuned offline
# byte-identically for any thread count, and untuned in an online comparison.
out = run(["simulate", "-"], json.dumps({**small, "controller": {"kind": "mpc"}}))
doc = json.loads(out.stdout) if out.returncode == 0 else {}
n = len(doc.get("samples", {}).get("t", []))
check("simulate mpc: its default weights, one plan of H pairs and positions per sample",
      out.returncode == 0 and doc["weights"] == [40, 20, 0, 1, 0] and n > 0 and len(doc["plans"]) == n
      and all(len(p["torques"]) == small["tuning"].get("horizon", 20) == len(p["path"]) for p in doc["plans"])
      and doc["samples"]["tau_left"][0] == doc["plans"][0]["torques"][0][1], out.stderr[:300])
mpc_config = json.dumps({**small, "controller": {"kind": "mpc"}, "tuning": {**small["tuning"], "mode": "offline"}})
outs = [run(["tune", *threads, "-"], mpc_config) for threads in (["--threads", "1"], ["--threads", "2"])]
doc = json.loads(outs[0].stdout) if outs[0].returncode == 0 else {}
check("tune mpc offline: 5 weights in the box, plans, byte-identical for 1 and 2 threads",
      all(o.returncode == 0 for o in outs) and outs[0].stdout == outs[1].stdout and doc["kind"] == "mpc"
      and len(doc["weights"]) == 5 and all(0 <= w for w in doc["weights"])
      and len(doc["plans"]) == len(doc["samples"]["t"]), outs[0].stderr[:300])
online = json.dumps({**small, "tuning": {**small["tuning"], "mode": "online"}})
out = run(["compare", "-"], online)
doc = json.loads(out.stdout) if out.returncode == 0 else {"controllers": [{}]}
sim = run(["simulate", "-"], json.dumps({**json.loads(online), "controller": {"kind": "mpc"}}))
check("compare online: the mpc entry is MPC with its default weights (simulate's run)",
      out.returncode == 0 and doc["controllers"][-1]["kind"] == "mpc"
      and doc["controllers"][-1]["weights"] == [40, 20, 0, 1, 0]
      and sim.returncode == 0 and json.loads(sim.stdout)["mse"] == doc["controllers"][-1]["mse"], out.stderr[:300])

finish()
