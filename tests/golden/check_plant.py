#!/usr/bin/env python3
"""Golden check: `cdnc simulate` with a `plant` section against plant_model.py,
an independent implementation of spec/PLANT.md's engine `model`.

usage: check_plant.py PATH/TO/cdnc

Each case runs the binary and the model on the same request and compares every
column of every row (the product's measured and applied-torque columns too),
the MSE and the scorecard: |a - b| <= 1e-9 * max(1, |a|, |b|).  Where a sensing
sigma is non-zero the model is fed the product's measured columns, and the
noise itself (measured minus the model's delayed real state) must have the
configured sigma.  Also checks that a plant at its defaults changes no bit, and
which columns a result carries.  Prints one line per case; exits non-zero on any
failure.
"""

import json
import math
import os
import statistics
import subprocess
import sys

sys.dont_write_bytecode = True
sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import plant_model as pm  # noqa: E402

TOL = 1e-9
W_GENTLE = [0.8, 0.1, 0.5, 0.6, 0.1, 0.4, 0.9, 0.1, 0.6,
            0.9, 0.5, 0.7, 0.9, -0.5, -0.7, 0.2, 0.2]
CIRCLE = {"kind": "circle", "radius": 1.5, "period": 50.0, "duration": 40.0}
EIGHT = {"kind": "figure_eight", "amplitude": 1.2, "period": 60.0, "duration": 40.0}
WAYPOINTS = {"kind": "waypoints", "points": [[0, 0], [1.5, 0.4], [3, 0], [4, 1.2]], "speed": 0.15}


def torques(n, scale):
    out, s = [], 7
    for _ in range(n):
        pair = []
        for _ in range(2):
            s = (1103515245 * s + 12345) % (1 << 31)
            pair.append(round(scale * (2.0 * s / (1 << 31) - 1.0), 6))
        out.append(pair)
    return out


# (name, configuration, weights, torques): every kind, every path, every plant step of PLANT.md.
# Closed loops amplify rounding-level differences; each case was screened with plant_model.py
# alone (initial_pose.x moved by 1e-14 moves no value by more than ~1e-11, relative), which is
# why the latency cases of the CDNC and of a whole sample's delay are short.
CASES = [
    ("cdnc_paper_sensing_latency_0.2", {"trajectory": {"duration": 12.0},
                                        "plant": {"sensing": {"latency": 0.2}}}, W_GENTLE, None),
    ("kanayama_circle_motor_latency_lag", {"controller": {"kind": "kanayama"}, "trajectory": CIRCLE,
                                           "plant": {"actuator": {"latency": 0.12, "time_constant": 0.05}}},
     None, None),
    ("ramsete_eight_heavier_lagged", {"controller": {"kind": "ramsete"}, "trajectory": EIGHT,
                                      "plant": {"robot": {"mass": 12.0, "inertia": 0.41},
                                                "actuator": {"time_constant": 0.3}}}, None, None),
    ("kanayama_paper_other_wheels", {"controller": {"kind": "kanayama"}, "trajectory": {"duration": 40.0},
                                     "plant": {"robot": {"wheel_radius": 0.08, "track_width": 0.41}}},
     None, None),
    ("open_loop_lag_40_substeps", {"trajectory": {"duration": 8.0},
                                   "plant": {"substeps": 40, "actuator": {"time_constant": 0.1}}},
     None, torques(20, 0.5)),
    ("ramsete_paper_whole_sample_latencies", {"controller": {"kind": "ramsete"}, "trajectory": {"duration": 16.0},
                                              "plant": {"sensing": {"latency": 0.4},
                                                        "actuator": {"latency": 0.4}}}, None, None),
    ("kanayama_circle_noise", {"controller": {"kind": "kanayama"}, "trajectory": CIRCLE,
                               "plant": {"sensing": {"position_noise": 0.01, "heading_noise": 0.02,
                                                     "velocity_noise": 0.01, "seed": 5}}}, None, None),
    ("cdnc_paper_noise_latency_lag", {"trajectory": {"duration": 40.0},
                                      "plant": {"sensing": {"latency": 0.08, "position_noise": 0.005},
                                                "actuator": {"time_constant": 0.05}}}, W_GENTLE, None),
    ("kanayama_waypoints_own_substeps", {"controller": {"kind": "kanayama"}, "trajectory": WAYPOINTS,
                                         "plant": {"substeps": 20, "sensing": {"latency": 0.06}}},
     None, None),
    ("ramsete_circle_fast_lag", {"controller": {"kind": "ramsete"}, "trajectory": CIRCLE,
                                 "plant": {"actuator": {"time_constant": 0.005}}}, None, None),
    ("open_loop_motor_latency_one_sample", {"trajectory": {"duration": 4.0},
                                            "plant": {"actuator": {"latency": 0.4}}}, None, torques(10, 1.0)),
    ("kanayama_fast_control_rate", {"controller": {"kind": "kanayama"}, "sample_time": 0.1, "substeps": 4,
                                    "trajectory": {"duration": 30.0},
                                    "plant": {"sensing": {"latency": 0.075, "heading_noise": 0.01},
                                              "actuator": {"latency": 0.05, "time_constant": 0.04},
                                              "robot": {"mass": 12.0}}}, None, None),
]


def simulate(exe, config, weights, torque_list):
    request = dict(config)
    if weights is not None:
        request["weights"] = weights
    if torque_list is not None:
        request["torques"] = torque_list
    out = subprocess.run([exe, "simulate", "-"], input=json.dumps(request), capture_output=True,
                         text=True, check=True)
    return json.loads(out.stdout)


def close(a, b, tol=TOL):
    if a is None or b is None:
        return a is None and b is None
    return abs(a - b) <= tol * max(1.0, abs(a), abs(b))


def check_case(exe, name, config, weights, torque_list):
    product = simulate(exe, config, weights, torque_list)
    samples = product["samples"]
    plant = config.get("plant", {})
    sensing, actuator = plant.get("sensing", {}), plant.get("actuator", {})
    noisy = any(sensing.get(k, 0) > 0 for k in ("position_noise", "heading_noise", "velocity_noise"))
    want_measured = noisy or sensing.get("latency", 0) > 0
    want_applied = actuator.get("latency", 0) > 0 or actuator.get("time_constant", 0) > 0
    problems = []
    for names, wanted in ((pm.MEASURED, want_measured), (pm.APPLIED, want_applied)):
        for column in names:
            if (column in samples) != wanted:
                problems.append("column %s %s" % (column, "missing" if wanted else "reported"))
    model = pm.run(config, weights=weights, torques=torque_list, measured=samples if noisy else None)
    ref = model["samples"]
    worst, where = 0.0, ""
    for column, values in samples.items():
        if len(values) != len(ref["t"]):
            problems.append("%s: %d rows, model %d" % (column, len(values), len(ref["t"])))
            continue
        for k, (a, b) in enumerate(zip(values, ref[column])):
            err = abs(a - b) / max(1.0, abs(a), abs(b))
            if err > worst:
                worst, where = err, "%s[%d] %r vs %r" % (column, k, a, b)
    if worst > TOL:
        problems.append("worst %.3g at %s" % (worst, where))
    if not close(product["mse"], model["mse"]):
        problems.append("mse %r vs %r" % (product["mse"], model["mse"]))
    for key, value in model["metrics"].items():
        if not close(product["metrics"].get(key), value):
            problems.append("metrics.%s %r vs %r" % (key, product["metrics"].get(key), value))
    if noisy:
        # m(k) - s(t_k - latency): the noise, of the configured sigma on each channel.
        steps, delay = model["steps"], model["sensing_steps"]
        channels = [("x_meas", 0, "position_noise"), ("y_meas", 1, "position_noise"),
                    ("theta_meas", 2, "heading_noise"), ("v_meas", 3, "velocity_noise"),
                    ("omega_meas", 4, "velocity_noise")]
        for column, index, sigma_name in channels:
            sigma = sensing.get(sigma_name, 0)
            noise = [samples[column][k] - model["states"][max(0, k * steps - delay)][index]
                     for k in range(len(samples["t"]))]
            spread = statistics.pstdev(noise)
            if sigma == 0 and spread > TOL:
                problems.append("%s has noise without a sigma" % column)
            if sigma > 0 and not (0.8 * sigma <= spread <= 1.2 * sigma):
                problems.append("%s noise sd %.4g, configured %.4g" % (column, spread, sigma))
    status = "FAIL" if problems else "PASS"
    print("%s %s: %d rows, worst %.2g%s" % (status, name, len(samples["t"]), worst,
                                            "" if not problems else "; " + "; ".join(problems)))
    return not problems


def check_defaults_change_nothing(exe):
    """A plant section with every field at its default: the same bytes as none."""
    base = {"controller": {"kind": "kanayama"}, "trajectory": {"duration": 20.0}}
    full = dict(base, plant={"engine": "model", "robot": {"mass": None}, "substeps": 10,
                             "sensing": {"latency": 0, "position_noise": 0, "seed": 3},
                             "actuator": {"latency": 0, "time_constant": 0},
                             "mujoco": {"friction": 0.5}})
    a, b = simulate(exe, base, None, None), simulate(exe, full, None, None)
    same = json.dumps(a, sort_keys=True) == json.dumps(b, sort_keys=True)
    print("%s plant_at_defaults_same_bytes" % ("PASS" if same else "FAIL"))
    return same


def main():
    exe = sys.argv[1]
    ok = check_defaults_change_nothing(exe)
    for case in CASES:
        ok = check_case(exe, *case) and ok
    print("%d cases" % (len(CASES) + 1))
    sys.exit(0 if ok else 1)


if __name__ == "__main__":
    main()
