#!/usr/bin/python3
"""Golden check: the C++ waypoint reference against waypoints_model.py (PATHS.md).

usage: check_waypoints.py PATH/TO/cdnc_waypoint_reference

Runs the driver on every case and compares the knots and every reference
column of every sample (past the path's end and a horizon past the run's end
included) to the independent model: a value passes if
|a - b| <= TOL * max(1, |a|, |b|), PATHS.md's contract.  Also compares the
feasibility warnings (which ones, and the largest value each names) and, for
invalid paths, the field the error names.  Prints one PASS/FAIL line per case
and exits non-zero on any failure.
"""

import json
import math
import random
import re
import subprocess
import sys
import os

sys.dont_write_bytecode = True  # keep the source tree clean
sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import waypoints_model as wm  # noqa: E402

TOL = 1e-9
COLUMNS = ["t", "x_ref", "y_ref", "theta_ref", "v_ref", "omega_ref",
           "wheel_right_ref", "wheel_left_ref"]


def lane_change():
    return [[0, 0], [1, 0], [2, 0], [3, 0.8], [4, 1.5], [5, 1.5], [6, 1.5]]


def warehouse_loop():
    """A rounded 6 m x 4 m rectangle: straight sides, corners of three points."""
    pts = []
    for cx, cy, a0 in [(5, 3, 0), (1, 3, 90), (1, 1, 180), (5, 1, 270)]:
        for da in (0, 45, 90):
            a = math.radians(a0 + da)
            pts.append([round(cx + math.cos(a), 6), round(cy + math.sin(a), 6)])
    return pts


def slalom():
    return [[0.8 * i, (1.0 if i % 2 else -1.0) * (0 if i in (0, 8) else 0.7)] for i in range(9)]


def random_loop(n, seed):
    rnd = random.Random(seed)
    pts = []
    for i in range(n):
        a = 2 * math.pi * i / n
        r = 3 + 0.1 * rnd.uniform(-1, 1)
        pts.append([r * math.cos(a), r * math.sin(a)])
    return pts


def random_walk(n, seed):
    rnd = random.Random(seed)
    x, y, h, pts = 0.0, 0.0, 0.0, [[0.0, 0.0]]
    for _ in range(n - 1):
        h += rnd.uniform(-0.6, 0.6)
        step = rnd.uniform(0.2, 0.6)
        x, y = x + step * math.cos(h), y + step * math.sin(h)
        pts.append([x, y])
    return pts


def times_for(n, seed, closed=False):
    rnd = random.Random(seed)
    t = [0.0]
    for _ in range(n - 1 + (1 if closed else 0)):
        t.append(round(t[-1] + rnd.uniform(1.0, 4.0), 3))
    return t


WALK = random_walk(50, 7)
CASES = [
    ("two_points_cubic_default", {"trajectory": {"points": [[0, 0], [1, 0.5]]}}),
    ("two_points_linear_times_held_end",
     {"trajectory": {"points": [[0.5, -0.2], [2, 1]], "times": [0, 7.3], "interpolation": "linear",
                     "duration": 12.0}}),
    ("lane_change_cubic_speed_past_end",
     {"trajectory": {"points": lane_change(), "speed": 0.25, "duration": 40.0}}),
    ("lane_change_linear_speed", {"trajectory": {"points": lane_change(), "speed": 0.15,
                                                 "interpolation": "linear"}}),
    ("warehouse_loop_closed_cubic_laps",
     {"trajectory": {"points": warehouse_loop(), "speed": 0.3, "closed": True, "duration": 150.0}}),
    ("warehouse_loop_closed_linear", {"trajectory": {"points": warehouse_loop(), "speed": 0.3,
                                                     "closed": True, "interpolation": "linear"}}),
    ("square_closed_linear_times_laps",
     {"trajectory": {"points": [[0, 0], [2, 0], [2, 2], [0, 2]], "times": [0, 10, 20, 30, 40],
                     "closed": True, "interpolation": "linear", "duration": 100.0}}),
    ("slalom_cubic_uneven_times_fine_ts",
     {"trajectory": {"points": slalom(), "times": times_for(9, 3)}, "sample_time": 0.1}),
    ("triangle_closed_cubic_times",
     {"trajectory": {"points": [[0, 0], [1.5, 0.2], [0.4, 1.1]], "times": [0, 6, 11, 19],
                     "closed": True, "duration": 50.0}}),
    ("random_loop_200_closed_cubic", {"trajectory": {"points": random_loop(200, 11), "speed": 0.2,
                                                     "closed": True}}),
    ("random_walk_50_cubic_times_horizon",
     {"trajectory": {"points": WALK, "times": times_for(50, 5), "duration": 170.0},
      "horizon": 20}),
    ("random_walk_50_linear_speed_horizon",
     {"trajectory": {"points": WALK, "speed": 0.12, "interpolation": "linear"}, "horizon": 25}),
    ("closed_cubic_times_horizon_laps",
     {"trajectory": {"points": warehouse_loop(), "times": times_for(12, 9, closed=True),
                     "closed": True, "duration": 90.0}, "horizon": 20}),
    ("open_duration_shorter_than_path",
     {"trajectory": {"points": WALK, "speed": 0.2, "duration": 20.0}}),
    ("offset_coordinates_1e4",
     {"trajectory": {"points": [[1e4 + x, -1e4 + y] for x, y in lane_change()], "speed": 0.2,
                     "duration": 45.0}}),
    ("coarse_ts_tight_corners_turn_warning",
     {"trajectory": {"points": [[0, 0], [1, 0], [0, 1], [1, 1]], "speed": 1.0,
                     "interpolation": "linear"}, "sample_time": 1.0}),
    ("fast_path_wheel_warning_custom_robot",
     {"trajectory": {"points": lane_change(), "speed": 1.2},
      "robot": {"wheel_radius": 0.05, "track_width": 0.5, "max_wheel_speed": 20.0}}),
]

# invalid paths: the field the error must name
ERRORS = [
    ("one_point", {"points": [[0, 0]]}, "trajectory.points"),
    ("closed_two_points", {"points": [[0, 0], [1, 0]], "closed": True}, "trajectory.points"),
    ("coordinate_out_of_range", {"points": [[0, 0], [1, 0], [2, 0], [3e6, 0]]}, "trajectory.points[3]"),
    ("repeated_point", {"points": [[0, 0], [1, 0], [1, 0]]}, "trajectory.points[2]"),
    ("closed_last_is_first", {"points": [[0, 0], [1, 0], [1, 1], [0, 0]], "closed": True},
     "trajectory.points[3]"),
    ("speed_zero", {"points": [[0, 0], [1, 0]], "speed": 0}, "trajectory.speed"),
    ("speed_too_high", {"points": [[0, 0], [1, 0]], "speed": 2000}, "trajectory.speed"),
    ("times_count", {"points": [[0, 0], [1, 0], [1, 1]], "times": [0, 1]}, "trajectory.times"),
    ("times_count_closed", {"points": [[0, 0], [1, 0], [1, 1]], "times": [0, 1, 2], "closed": True},
     "trajectory.times"),
    ("times_start", {"points": [[0, 0], [1, 0], [1, 1]], "times": [1, 2, 3]}, "trajectory.times[0]"),
    ("times_not_increasing", {"points": [[0, 0], [1, 0], [1, 1]], "times": [0, 2, 2]},
     "trajectory.times[2]"),
    ("times_too_late", {"points": [[0, 0], [1, 0], [1, 1]], "times": [0, 1, 2e6]}, "trajectory.times[2]"),
]


def close(a, b):
    return abs(a - b) <= TOL * max(1.0, abs(a), abs(b))


def number_in(message, pattern):
    m = re.search(pattern, message)
    return float(m.group(1)) if m else None


def check_case(name, case, got):
    traj = case["trajectory"]
    ts = case.get("sample_time", 0.4)
    robot = case.get("robot", {})
    problems = []
    if "error" in got:
        return ["refused: %s" % got["error"]]
    want_knots = wm.knots(traj)
    if len(got["knots"]) != len(want_knots) or not all(map(close, got["knots"], want_knots)):
        problems.append("knots differ: %s vs %s" % (got["knots"][:5], want_knots[:5]))
    n = wm.samples_for(traj, ts, case.get("horizon", 0))
    if got["samples"] != n:
        return problems + ["%d samples, expected %d" % (got["samples"], n)]
    want = wm.reference(traj, n, ts, robot)
    worst = 0.0
    for col in COLUMNS:
        for k, (a, b) in enumerate(zip(got[col], want[col])):
            err = abs(a - b) / max(1.0, abs(a), abs(b))
            worst = max(worst, err)
            if err > TOL and len(problems) < 5:
                problems.append("%s[%d] = %.17g, model %.17g" % (col, k, a, b))
    # warnings: the same kinds, in the documented order, naming the same largest value
    kinds = []
    for w in got["warnings"]:
        if w["field"] != "trajectory":
            problems.append("warning field %r" % w["field"])
        if "rad/s on the" in w["message"]:
            kinds.append(("wheel", abs(number_in(w["message"], r"needs (-?[0-9.e+-]+) rad/s"))))
        elif "turns by" in w["message"]:
            kinds.append(("turn", number_in(w["message"], r"turns by ([0-9.e+-]+) rad")))
        else:
            problems.append("unknown warning %r" % w["message"])
    expected = wm.warnings(want, robot, ts, wm.samples_for(traj, ts))
    if [k for k, _ in kinds] != [k for k, _ in expected]:
        problems.append("warnings %s, model %s" % (got["warnings"], expected))
    else:
        for (kind, value), (_, model) in zip(kinds, expected):
            if value is None or float("%.4g" % model) != value:
                problems.append("%s warning names %s, model %.6g" % (kind, value, model))
    return problems, worst


def main():
    if len(sys.argv) != 2:
        print(__doc__)
        return 2
    driver = sys.argv[1]
    inputs = [case for _, case in CASES] + [{"trajectory": traj} for _, traj, _ in ERRORS]
    out = subprocess.run([driver], input=json.dumps(inputs), capture_output=True, text=True, timeout=60)
    if out.returncode != 0:
        print("FAIL driver exited %d: %s" % (out.returncode, out.stderr))
        return 1
    answers = json.loads(out.stdout)
    failed = 0
    warned = 0
    for (name, case), got in zip(CASES, answers[:len(CASES)]):
        result = check_case(name, case, got)
        problems, worst = result if isinstance(result, tuple) else (result, float("nan"))
        warned += bool(got.get("warnings"))
        if problems:
            failed += 1
            print("FAIL %s: %s" % (name, "; ".join(problems)))
        else:
            print("PASS %s (%d samples, worst relative difference %.2g, %d warnings)"
                  % (name, got["samples"], worst, len(got["warnings"])))
    for (name, traj, field), got in zip(ERRORS, answers[len(CASES):]):
        try:
            wm.validate(traj)
            model = None
        except wm.Invalid as e:
            model = e.field
        error = got.get("error")
        if model != field:
            failed += 1
            print("FAIL %s: the model names %s, the case expects %s" % (name, model, field))
        elif not error or error["field"] != field or field not in error["message"]:
            failed += 1
            print("FAIL %s: %s, expected field %s" % (name, error, field))
        else:
            print("PASS %s: %s" % (name, error["message"]))
    # The cases must exercise both warnings and quiet paths, or the comparison proves little.
    if not 0 < warned < len(CASES):
        failed += 1
        print("FAIL: %d of %d cases warn; expected some but not all" % (warned, len(CASES)))
    print("%d of %d cases failed" % (failed, len(CASES) + len(ERRORS)))
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main())
