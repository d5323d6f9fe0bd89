"""Issue 17: the number shown for tuned weights is the number the swarm ranked them by. For the
default offline run of every kind (chaotic loops, where a 1e-11 difference between two plant
implementations grew into whole units), over several seeds: best_mse never rises, equals the
swarm's best fitness (cost_weights all 1) and the reported mse at the end, and `cdnc simulate`
of the tuned weights gives that mse exactly (the JSON numbers round-trip)."""
import json
import os
import sys

sys.dont_write_bytecode = True  # keep the source tree clean
sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from harness import check, finish, run  # noqa: E402

CASES = [(kind, {"pso": {"seed": seed}}) for kind in ("cdnc", "kanayama", "ramsete") for seed in (1, 2, 3, 4, 5)]
# The two runs issue 17 reported (best_mse 236.8, 236.8, 246.8 ... and 194.5 then 235.3).
CASES += [("cdnc", {"pso": {"particles": 10, "iterations": 8, "seed": 7}}), ("cdnc", {"pso": {"seed": 1}})]

for kind, extra in CASES:
    config = {"controller": {"kind": kind}, "tuning": {"mode": "offline"}, **extra}
    name = f"{kind} offline {json.dumps(extra['pso'])}"
    out = run(["tune", "-"], json.dumps(config))
    if out.returncode != 0:
        check(f"{name}: tune exits 0", False, out.stderr)
        continue
    doc = json.loads(out.stdout)
    best = doc["iterations"]["best_mse"]
    fitness = doc["swarm"]["best_fitness"]
    check(f"{name}: best_mse never rises", all(b <= a for a, b in zip(best, best[1:])), best)
    check(f"{name}: best_mse is the swarm's best fitness at every iteration", best == fitness,
          [(a, b) for a, b in zip(best, fitness) if a != b][:3])
    check(f"{name}: the last best_mse is the reported mse", best[-1] == doc["mse"], (best[-1], doc["mse"]))
    again = run(["simulate", "-"], json.dumps({**config, "weights": doc["weights"]}))
    check(f"{name}: cdnc simulate of the tuned weights gives the tuned mse exactly",
          again.returncode == 0 and json.loads(again.stdout)["mse"] == doc["mse"],
          again.stderr or (json.loads(again.stdout)["mse"], doc["mse"]))

finish()
