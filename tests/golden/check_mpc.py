#!/usr/bin/env python3
"""Golden check: controller.kind mpc's reported plans (spec/BASELINES.md, `mpc`).

usage: check_mpc.py PATH/TO/cdnc

Runs `cdnc simulate` with controller.kind mpc and, at several samples k, takes
the reported state (row k) and plan, then, independently of the product:
  - recomputes J(U) of the plan's torques from BASELINES.md with
    reference_model's plant (disturbance off: the prediction model) and
    reference: it must equal the reported objective to 1e-9 relative, and the
    predicted positions must equal the plan's path;
  - starts SciPy's L-BFGS-B (box ±torque_limit, its own finite-difference
    gradient) at the plan: it must find no J lower by more than 0.1 %.
Cases: the default configuration (default weights, H = 20) and one with a
discount, a terminal weight and a heading weight, where the wheel clamp and
the torque box are active.  Prints PASS/FAIL per check; exit 1 on any failure.
"""

import json
import math
import os
import sys
import time

sys.dont_write_bytecode = True
sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import numpy as np  # noqa: E402
from scipy.optimize import minimize  # noqa: E402

import reference_model as rm  # noqa: E402
from check_simulate import run_binary  # noqa: E402

failures = 0


def check(name, ok, detail=""):
    global failures
    print(("PASS " if ok else "FAIL ") + name + ("" if ok else ": " + str(detail)))
    if not ok:
        failures += 1


def objective(cfg, ref, k, state, u, weights, discount, path_out=None):
    """BASELINES.md's J(U) at sample k from `state`, u = [tau_r(0), tau_l(0), ...]."""
    qx, qy, qth, qw, qT = weights
    model_cfg = rm.deep_merge(cfg, {"disturbance": {"amplitude": 0.0}})
    plant = rm.Plant(model_cfg)
    ts = float(cfg["sample_time"])
    horizon = len(u) // 2
    s = tuple(state)
    total = 0.0
    for j in range(1, horizon + 1):
        s = plant.step(s, (k + j - 1) * ts, u[2 * (j - 1)], u[2 * (j - 1) + 1])
        x, y, th, v, w = s
        rf = ref[k + j]
        dx, dy = rf["x"] - x, rf["y"] - y
        c, sn = math.cos(th), math.sin(th)
        ex = dx * c + dy * sn
        ey = dy * c - dx * sn
        eth = rm.wrap(rf["theta"] - th)
        wr, wl = plant.wheels(v, w)
        stage = (qx * ex * ex + qy * ey * ey + qth * eth * eth
                 + qw * ((rf["wrr"] - wr) ** 2 + (rf["wrl"] - wl) ** 2))
        total += discount ** (j - 1) * stage
        if j == horizon:
            total += qT * (ex * ex + ey * ey)
        if path_out is not None:
            path_out.append((x, y))
    return total


def run_case(exe, name, request, samples_at):
    start = time.time()
    doc = run_binary(exe, request)
    cfg = rm.deep_merge(rm.DEFAULTS, request)
    weights = doc["weights"]
    discount = float(cfg["controller"].get("mpc", {}).get("discount", 1.0))
    limit = float(cfg["controller"]["torque_limit"])
    horizon = int(request.get("tuning", {}).get("horizon", 20))  # the default H (config.hpp)
    n = len(doc["samples"]["t"])
    ref = rm.reference(cfg, n + horizon)
    check(f"{name}: one plan per sample", len(doc["plans"]) == n, len(doc["plans"]))
    cols = doc["samples"]
    active_box = active_clamp = False
    for k in samples_at:
        plan = doc["plans"][k]
        state = [cols[c][k] for c in ("x", "y", "theta", "v", "omega")]
        u = [q for pair in plan["torques"] for q in pair]
        path = []
        j_model = objective(cfg, ref, k, state, u, weights, discount, path)
        j_plan = plan["objective"]
        check(f"{name} k={k}: J recomputed from BASELINES.md = reported {j_plan:.9g}",
              abs(j_model - j_plan) <= 1e-9 * max(1.0, abs(j_plan)), f"model {j_model!r}")
        worst = max(max(abs(a - b) for a, b in zip(p, q)) for p, q in zip(path, plan["path"]))
        check(f"{name} k={k}: predicted path = the plan's path", worst <= 1e-9, worst)
        check(f"{name} k={k}: torques inside the box", all(abs(q) <= limit for q in u))
        active_box = active_box or any(abs(abs(q) - limit) < 1e-9 for q in u)
        plant = rm.Plant(rm.deep_merge(cfg, {"disturbance": {"amplitude": 0.0}}))
        s = tuple(state)
        for j in range(horizon):
            s = plant.step(s, 0.0, u[2 * j], u[2 * j + 1])
            active_clamp = active_clamp or max(abs(wh) for wh in plant.wheels(s[3], s[4])) >= plant.wmax - 1e-9
        result = minimize(lambda z: objective(cfg, ref, k, state, list(z), weights, discount),
                          np.array(u), method="L-BFGS-B", bounds=[(-limit, limit)] * len(u),
                          options={"maxiter": 60})
        check(f"{name} k={k}: L-BFGS-B from the plan finds no J lower by more than 0.1 % "
              f"({result.fun:.9g} vs {j_plan:.9g})", result.fun >= j_plan * (1 - 1e-3), result.fun)
        # The check can fail: from a plan half-way to zero torques, L-BFGS-B does find lower J.
        worse = [0.5 * q for q in u]
        j_worse = objective(cfg, ref, k, state, worse, weights, discount)
        control = minimize(lambda z: objective(cfg, ref, k, state, list(z), weights, discount),
                           np.array(worse), method="L-BFGS-B", bounds=[(-limit, limit)] * len(u),
                           options={"maxiter": 60})
        check(f"{name} k={k}: (control) from a worse start, L-BFGS-B lowers J by more than 0.1 %",
              j_worse <= j_plan or control.fun < j_worse * (1 - 1e-3), (j_worse, control.fun))
    print(f"     {name}: {time.time() - start:.1f} s; torque box active: {active_box}, wheel clamp active: {active_clamp}")
    return active_box, active_clamp


def main():
    if len(sys.argv) != 2:
        print(__doc__)
        return 2
    exe = sys.argv[1]
    run_case(exe, "default", {"controller": {"kind": "mpc"}, "trajectory": {"duration": 30}}, [0, 1, 12, 40])
    box, clamp = run_case(exe, "shaped", {
        "controller": {"kind": "mpc", "mpc": {"discount": 0.9}},
        "weights": [200, 200, 5, 0.01, 2000],
        "initial_pose": {"x": 1.5, "y": -1.0, "theta": 2.0},
        "robot": {"max_wheel_speed": 6},
        "tuning": {"horizon": 12},
        "trajectory": {"duration": 12}}, [0, 3, 10])
    check("the shaped case has the torque box active in a plan", box)
    check("the shaped case has the wheel clamp active in a prediction", clamp)
    print("PASS all" if failures == 0 else f"FAIL {failures} check(s)")
    return 1 if failures else 0


if __name__ == "__main__":
    sys.exit(main())
