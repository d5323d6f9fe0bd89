#!/usr/bin/env python3
"""Golden check: `cdnc simulate` against the independent reference_model.py.

usage: check_simulate.py PATH/TO/cdnc

For every case, runs the binary on the request, runs reference_model.simulate
on the same configuration, and compares every column of every row and the mse.
A value passes if |a - b| <= TOL * max(1, |a|, |b|).  Prints one PASS/FAIL line
per case and exits non-zero on any failure.
"""

import json
import math
import os
import subprocess
import sys
import time

sys.dont_write_bytecode = True  # keep the source tree clean
sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import reference_model as rm  # noqa: E402

TOL = 1e-9

W_PAPER = [0.5, 0.1, 0.2, 0.3, 0.1, 0.2, 1.0, 0.2, 0.3,
           1.5, 0.5, 1.0, 1.5, -0.5, -1.0, 0.3, 0.3]
# a gentle tracking controller: forward torque from e_x, turning torque from e_y, e_theta
W_GENTLE = [0.8, 0.1, 0.5, 0.6, 0.1, 0.4, 0.9, 0.1, 0.6,
            0.9, 0.5, 0.7, 0.9, -0.5, -0.7, 0.2, 0.2]
# large gains and memory: torques sit on the limit much of the time
W_SAT = [3.0, 1.0, 2.0, 3.0, 1.0, 2.0, 3.0, 1.0, 2.0,
         3.0, 2.5, 3.0, 3.0, -2.5, -3.0, 0.5, 0.5]
W_GENTLE_HALF = [0.5 * x for x in W_GENTLE[:15]] + W_GENTLE[15:]
W_GENTLE_NOMEM = W_GENTLE[:15] + [0.0, 0.0]

# Closed-loop runs amplify rounding-level differences (a different but equally
# valid order of floating-point operations).  Each closed-loop case below was
# screened with reference_model alone: perturbing initial_pose.x by 1e-14 moves
# no value by more than ~2e-11 (relative), so a 1e-9 tolerance has margin.
# Long runs of aggressive controllers (e.g. W_PAPER over the full 300 samples)
# amplify 1e-16 differences to ~1e-8 and are not suitable for a 1e-9 check.


def torque_list(n, scale, seed):
    """Deterministic pseudo-random torque pairs in [-scale, scale]."""
    out, s = [], seed
    for _ in range(n):
        pair = []
        for _ in range(2):
            s = (1103515245 * s + 12345) % (1 << 31)
            pair.append(round(scale * (2.0 * s / (1 << 31) - 1.0), 6))
        out.append(pair)
    return out


CASES = [
    ("paper_default_closed_40s",
     {"trajectory": {"duration": 40.0}}, W_PAPER, None),
    ("paper_zero_torque_5", {}, None, [[0.0, 0.0]] * 5),
    ("circle_R1.7_P45_heavy_robot",
     {"trajectory": {"kind": "circle", "radius": 1.7, "period": 45.0, "duration": 60.0},
      "robot": {"mass": 14.0, "inertia": 0.55}},
     W_GENTLE_HALF, None),
    ("figure8_A1.3_P50_Ts0.25_sub7",
     {"trajectory": {"kind": "figure_eight", "amplitude": 1.3, "period": 50.0,
                     "duration": 50.0},
      "sample_time": 0.25, "substeps": 7},
     W_PAPER, None),
    ("circle_wheel_clamp_bites_maxw3",
     {"trajectory": {"kind": "circle", "radius": 0.8, "period": 20.0, "duration": 30.0},
      "robot": {"max_wheel_speed": 3.0}},
     W_GENTLE_HALF, None),
    ("paper_big_wheels_strong_disturbance",
     {"trajectory": {"duration": 40.0},
      "robot": {"wheel_radius": 0.1, "track_width": 0.5, "mass": 8.0, "inertia": 0.25},
      "disturbance": {"amplitude": 0.3, "frequency": 5.0}},
     W_GENTLE, None),
    ("circle_no_disturbance_offset_pose",
     {"trajectory": {"kind": "circle", "radius": 1.2, "period": 30.0, "duration": 45.0},
      "disturbance": {"amplitude": 0.0},
      "initial_pose": {"x": -0.5, "y": 1.0, "theta": 2.5}},
     W_GENTLE_HALF, None),
    ("saturating_weights_limit1.5",
     {"trajectory": {"kind": "circle", "duration": 24.0},
      "controller": {"torque_limit": 1.5}},
     W_SAT, None),
    ("openloop_beyond_limit_fewer_pairs",
     {"trajectory": {"duration": 30.0}},
     None, [[5.0, -7.0], [10.0, 10.0], [-4.0, 3.5], [0.5, -0.25]] + torque_list(33, 6.0, 7)),
    ("duration_not_multiple_Ts0.3",
     {"trajectory": {"kind": "circle", "radius": 2.0, "period": 40.0, "duration": 37.3},
      "sample_time": 0.3, "substeps": 5},
     W_GENTLE_NOMEM, None),
    ("Ts1.0_sub3_large_slow_disturbance",
     {"trajectory": {"kind": "figure_eight", "amplitude": 0.7, "period": 80.0,
                     "duration": 80.0},
      "sample_time": 1.0, "substeps": 3,
      "disturbance": {"amplitude": 0.5, "frequency": 0.7}},
     W_GENTLE_NOMEM, None),
    ("openloop_full_run_sub20_theta_wrap",
     {"substeps": 20, "initial_pose": {"x": 0.0, "y": -0.3, "theta": 7.5},
      "controller": {"torque_limit": 2.0}},
     None, torque_list(300, 0.4, 12345)),
]


LANE = [[0, 0], [1, 0], [1.5, 0.4], [2, 0.8], [3, 0.8]]
LOOP = [[1.0, 0.0], [0.7, 0.7], [0.0, 1.0], [-0.7, 0.7], [-1.0, 0.0], [-0.7, -0.7], [0.0, -1.0], [0.7, -0.7]]
# Waypoint paths (PATHS.md): the reference from waypoints_model.py, the plant from
# reference_model.py; screened like the cases above (a 1e-14 nudge of initial_pose.x moves
# nothing by more than ~1e-11).
CASES += [
    ("waypoints_lane_cubic_speed_rests_past_end",
     {"trajectory": {"kind": "waypoints", "points": LANE, "speed": 0.2, "duration": 24.0},
      "initial_pose": {"x": 0.0, "y": -0.1, "theta": 0.0}},
     W_GENTLE_HALF, None),
    ("waypoints_loop_closed_cubic_two_laps_kanayama",
     {"trajectory": {"kind": "waypoints", "points": LOOP, "closed": True, "speed": 0.25, "duration": 50.0},
      "controller": {"kind": "kanayama"}, "initial_pose": {"x": 1.1, "y": 0.0, "theta": 1.6}},
     None, None),
    ("waypoints_times_linear_ramsete_Ts0.25",
     {"trajectory": {"kind": "waypoints", "points": LANE, "times": [0, 4, 7, 10, 15],
                     "interpolation": "linear"},
      "controller": {"kind": "ramsete"}, "sample_time": 0.25, "initial_pose": {"x": 0.0, "y": 0.05, "theta": 0.0}},
     None, None),
    ("waypoints_closed_times_cdnc_default_duration",
     {"trajectory": {"kind": "waypoints", "points": LOOP, "closed": True,
                     "times": [0, 3, 6, 9, 12, 15, 18, 21, 24]},
      "initial_pose": {"x": 1.0, "y": 0.0, "theta": 1.57}},
     W_GENTLE_HALF, None),
    ("waypoints_openloop_torques",
     {"trajectory": {"kind": "waypoints", "points": LANE, "speed": 0.3}},
     None, torque_list(25, 0.5, 99)),
]


def run_binary(exe, request, command="simulate"):
    proc = subprocess.run([exe, command, "-"], input=json.dumps(request),
                          stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                          universal_newlines=True, timeout=60)
    if proc.returncode != 0:
        raise RuntimeError("cdnc exited %d: %s" % (proc.returncode, proc.stderr.strip()))
    return json.loads(proc.stdout)


def rel_diff(a, b):
    if a is None or b is None:
        return float("inf")
    if math.isinf(a) or math.isinf(b) or math.isnan(a) or math.isnan(b):
        return 0.0 if (a == b or (math.isnan(a) and math.isnan(b))) else float("inf")
    return abs(a - b) / max(1.0, abs(a), abs(b))


def check_case(exe, name, config, weights, torques):
    request = dict(config)
    if weights is not None:
        request["weights"] = weights
    if torques is not None:
        request["torques"] = torques
    out = run_binary(exe, request)
    cols, mse = rm.simulate(config, weights=weights, torques=torques)
    worst, where = 0.0, "-"
    problems = []
    samples = out.get("samples", {})
    for c in rm.COLUMNS:
        got = samples.get(c)
        if got is None:
            problems.append("missing column %s" % c)
            continue
        if len(got) != len(cols[c]):
            problems.append("column %s has %d rows, expected %d" % (c, len(got), len(cols[c])))
            continue
        for k, (a, b) in enumerate(zip(got, cols[c])):
            d = rel_diff(a, b)
            if d > worst:
                worst, where = d, "%s[%d] (cdnc %r, ref %r)" % (c, k, a, b)
    d = rel_diff(out.get("mse"), mse)
    if d > worst:
        worst, where = d, "mse (cdnc %r, ref %r)" % (out.get("mse"), mse)
    ok = not problems and worst <= TOL
    rows = len(cols["t"])
    print("%s %-38s rows=%4d max_diff=%.3e at %s%s" % (
        "PASS" if ok else "FAIL", name, rows, worst, where,
        ("  " + "; ".join(problems)) if problems else ""))
    return ok


def main():
    if len(sys.argv) != 2:
        print(__doc__)
        return 2
    exe = sys.argv[1]
    start = time.time()
    failures = 0
    for name, config, weights, torques in CASES:
        try:
            if not check_case(exe, name, config, weights, torques):
                failures += 1
        except Exception as exc:  # noqa: BLE001
            print("FAIL %-38s error: %s" % (name, exc))
            failures += 1
    print("%d/%d cases passed in %.1f s" % (len(CASES) - failures, len(CASES),
                                           time.time() - start))
    return 1 if failures else 0


if __name__ == "__main__":
    sys.exit(main())
