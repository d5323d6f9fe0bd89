#!/usr/bin/env python3
"""`cdnc optimizers`, `optimizers-summary` and tune with tuning.optimizer, end to end."""
import json

from harness import check, finish, run

SMALL = {"controller": {"kind": "kanayama"}, "trajectory": {"duration": 8},
         "pso": {"particles": 8, "iterations": 4},
         "tuning": {"mode": "offline", "cmaes": {"population": 8}, "xnes": {"population": 8},
                    "sade": {"population": 8}}}
doc = json.dumps(SMALL)

whole = run(["optimizers", "--seeds", "1-3", "-"], doc)
check("optimizers exits 0", whole.returncode == 0, whole.stderr)
summary = json.loads(whole.stdout)
names = [o["optimizer"] for o in summary["optimizers"]]
check("every optimiser by default, in order", names == ["pso", "cmaes", "xnes", "sade"], names)
check("a run per seed", all(o["runs"] == 3 for o in summary["optimizers"]))
check("equal budgets: 8 + 32 evaluations each",
      all(o["evaluations"]["median"] == 40 for o in summary["optimizers"]), summary["optimizers"])
check("the curve has a point per grid point",
      all(len(o["curve"]["median"]) == len(summary["grid"]) for o in summary["optimizers"]))
check("the ECDF holds every run, ascending",
      all(o["final_mse"] == sorted(o["final_mse"]) and len(o["final_mse"]) == 3 for o in summary["optimizers"]))

lines = ""
for i in range(3):
    shard = run(["optimizers", "--seeds", "1-3", "--shard", f"{i}/3", "-"], doc)
    check(f"shard {i}/3 exits 0", shard.returncode == 0, shard.stderr)
    lines += shard.stdout
check("the shards hold every run once", len(lines.splitlines()) == 12, lines)
merged = run(["optimizers-summary"], lines)
check("optimizers-summary exits 0", merged.returncode == 0, merged.stderr)
m = json.loads(merged.stdout)


def deterministic(s):
    for o in s["optimizers"]:
        o.pop("evaluations_per_second")
    return s


check("the shards' summary is the whole run's (but the wall clock's rate)",
      deterministic(m) == deterministic(json.loads(whole.stdout)))

bad = run(["optimizers", "--optimizers", "pso,bfgs", "-"], doc)
check("an unknown optimiser exits 2 naming --optimizers", bad.returncode == 2 and "--optimizers" in bad.stderr,
      bad.stderr)
bad = run(["optimizers", "--seeds", "5-1", "-"], doc)
check("a bad seed list exits 2 naming --seeds", bad.returncode == 2 and "--seeds" in bad.stderr, bad.stderr)
bad = run(["optimizers", "-"], json.dumps({"tuning": {"cmaes": {"population": 2}}}))
check("a bad setting exits 2 naming the field",
      bad.returncode == 2 and "tuning.cmaes.population" in bad.stderr, bad.stderr)

tuned = run(["tune", "-"], json.dumps({**SMALL, "tuning": {**SMALL["tuning"], "optimizer": "cmaes"}}))
check("tune with cmaes exits 0", tuned.returncode == 0, tuned.stderr)
t = json.loads(tuned.stdout)
check("a cmaes result names its optimiser and evaluations", t.get("optimizer") == "cmaes" and t["evaluations"] == 40,
      {k: t.get(k) for k in ("optimizer", "evaluations")})
plain = json.loads(run(["tune", "-"], doc).stdout)
check("a pso result carries no optimizer or evaluations field",
      "optimizer" not in plain and "evaluations" not in plain and "evaluations" not in plain["iterations"])
for threads in ("1", "2"):
    again = run(["tune", "--threads", threads, "-"], json.dumps({**SMALL, "tuning": {**SMALL["tuning"], "optimizer": "sade"}}))
    if threads == "1":
        first = again.stdout
    else:
        check("sade's output is the same bytes on 1 and 2 threads", again.stdout == first)
finish()
