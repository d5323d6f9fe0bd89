"""`cdnc path` and waypoint paths on the command line (issue 19): the CSV read into a trajectory
object, bad lines and bad points exit 2 naming them, the preview's columns and warnings, and every
command (simulate, tune in both modes, compare) running a waypoint path with its warnings."""
import json
import math
import os
import sys

sys.dont_write_bytecode = True
sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from harness import check, finish, run  # noqa: E402

EXAMPLES = os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "..", "examples", "paths")
PREVIEW_COLUMNS = {"t", "x_ref", "y_ref", "theta_ref", "v_ref", "omega_ref", "wheel_right_ref", "wheel_left_ref"}


def path(args, stdin=""):
    out = run(["path", *args], stdin)
    return out, (json.loads(out.stdout) if out.returncode == 0 else None)


# The examples read, each as a trajectory object that a configuration takes as it is.
for name, args in (("lane-change.csv", []), ("warehouse-loop.csv", ["--closed"]), ("slalom.csv", [])):
    out, doc = path([*args, os.path.join(EXAMPLES, name)])
    check(f"path {name} exits 0 with a waypoints trajectory", out.returncode == 0 and doc["kind"] == "waypoints"
          and len(doc["points"]) >= 5 and doc["closed"] == ("--closed" in args), out.stderr)
    if doc:
        sim = run(["simulate", "-"], json.dumps({"trajectory": doc, "controller": {"kind": "kanayama"}}))
        res = json.loads(sim.stdout) if sim.returncode == 0 else {}
        check(f"simulate runs {name} to its last knot, with warnings []",
              sim.returncode == 0 and res["warnings"] == [] and res["outcome"] == "completed", sim.stderr)

out, doc = path(["examples/none.csv"])
check("path of a missing file exits 2", out.returncode == 2 and "cannot read" in out.stderr, out.stderr)

# The flags land in the object; times come from a t,x,y file.
out, doc = path(["--speed", "0.5", "--interpolation", "linear", "-"], "x,y\n0,0\n1,0\n1,1\n")
check("path --speed --interpolation: the object has them",
      doc == {"kind": "waypoints", "points": [[0.0, 0.0], [1.0, 0.0], [1.0, 1.0]], "speed": 0.5,
              "interpolation": "linear", "closed": False}, doc)
out, doc = path(["-"], "# times\nt,x,y\n0,0,0\n2,1,0\n5,1,1\n")
check("path of t,x,y lines gives times", doc and doc["times"] == [0.0, 2.0, 5.0], out.stdout + out.stderr)
out, doc = path(["--closed", "-"], "t,x,y\n0,0,0\n2,1,0\n4,1,1\n6,0,0\n")
check("path --closed with times: the last line's time is the period",
      doc and doc["times"] == [0.0, 2.0, 4.0, 6.0] and len(doc["points"]) == 3, out.stdout + out.stderr)

BAD = [
    ([], "x,y\n0,0\n1,0\n\n# a comment\n1.0,abc\n", 'line 6: expected 2 or 3 numbers, got "1.0,abc"'),
    ([], "0,0\n1,0\n2,0,5\n", "line 3: expected 2 numbers, as on line 1"),
    ([], "0,0\n0,0\n", "trajectory.points[1] must be at least 1e-9 m from trajectory.points[0]"),
    ([], "0,0\n", "trajectory.points must have 2 to 10000 points, got 1"),
    (["--closed"], "0,0\n1,0\n", "trajectory.points must have 3 to 10000 points with trajectory.closed, got 2"),
    ([], "t,x,y\n0,0,0\n2,1,0\n1,2,0\n", "trajectory.times[2] must be greater than trajectory.times[1]"),
    ([], "t,x,y\n1,0,0\n2,1,0\n", "trajectory.times[0] must be 0, got 1"),
    (["--speed", "0"], "0,0\n1,0\n", "trajectory.speed must be greater than 0"),
    (["--speed", "fast"], "0,0\n1,0\n", "--speed must be a number"),
    (["--interpolation", "quadratic"], "0,0\n1,0\n", "--interpolation must be cubic or linear"),
]
for args, text, message in BAD:
    out = run(["path", *args, "-"], text)
    check(f"path {' '.join(args)} refuses: {message}", out.returncode == 2 and message in out.stderr, out.stderr)

# The preview: the reference's columns over N samples and the warnings, no controller.
config = {"trajectory": {"kind": "waypoints", "points": [[0, 0], [1, 0], [1, 1]], "speed": 0.25},
          "sample_time": 0.5}
out = run(["path", "--preview", "-"], json.dumps(config))
doc = json.loads(out.stdout) if out.returncode == 0 else {}
n = round(((1 + 1) / 0.25) / 0.5)
check("path --preview prints the 8 reference columns over N samples (duration = the last knot)",
      out.returncode == 0 and set(doc["samples"]) == PREVIEW_COLUMNS and doc["duration"] == 8.0
      and all(len(v) == n for v in doc["samples"].values()) and doc["warnings"] == [], out.stdout[:300] + out.stderr)
fast = {"trajectory": {"kind": "waypoints", "points": [[0, 0], [10, 0], [10, 10]], "times": [0, 1, 2]},
        "sample_time": 0.1}
out = run(["path", "--preview", "-"], json.dumps(fast))
doc = json.loads(out.stdout) if out.returncode == 0 else {}
check("path --preview warns when the wheels cannot follow",
      out.returncode == 0 and any("robot.max_wheel_speed is 13.33" in w["message"] and w["field"] == "trajectory"
                                  for w in doc["warnings"]), doc.get("warnings"))
out = run(["path", "--preview", "-"], json.dumps({"trajectory": {"kind": "waypoints", "radius": 2,
                                                                   "points": [[0, 0], [1, 0]]}}))
check("path --preview refuses radius for waypoints (exit 2, naming it)",
      out.returncode == 2 and "trajectory.radius is not a field of trajectory.kind \"waypoints\"" in out.stderr, out.stderr)
out = run(["path", "--preview", "-"], json.dumps({"trajectory": {"kind": "circle", "closed": True}}))
check("path --preview refuses closed for a circle", out.returncode == 2 and "trajectory.closed is not a field" in out.stderr,
      out.stderr)

# Every command on a waypoint path: simulate (each kind), tune in both modes, compare.
lane = {"kind": "waypoints", "points": [[0, 0], [1, 0], [1.5, 0.4], [2, 0.8], [3, 0.8]], "speed": 0.25}
small = {"trajectory": lane, "initial_pose": {"x": 0, "y": -0.05, "theta": 0},
         "pso": {"particles": 6, "iterations": 3, "seed": 5}, "tuning": {"horizon": 4, "warmup_iterations": 6}}
for kind in ("kanayama", "ramsete"):
    out = run(["simulate", "-"], json.dumps({**small, "controller": {"kind": kind}}))
    res = json.loads(out.stdout) if out.returncode == 0 else {}
    check(f"simulate {kind} on a waypoint path tracks it", out.returncode == 0 and res["outcome"] == "completed"
          and len(res["samples"]["t"]) == round((2 + 2 * math.hypot(0.5, 0.4)) / 0.25 / 0.4) and res["metrics"]["max_position"] < 0.5, out.stderr)
for mode in ("online", "offline"):
    config = json.dumps({**small, "tuning": {**small["tuning"], "mode": mode}})
    outs = [run(["tune", *threads, "-"], config) for threads in (["--threads", "1"], ["--threads", "2"])]
    doc = json.loads(outs[0].stdout) if outs[0].returncode == 0 else {}
    check(f"tune {mode} on a waypoint path: completed, warnings [], same bytes for 1 and 2 threads",
          all(o.returncode == 0 for o in outs) and outs[0].stdout == outs[1].stdout and doc["warnings"] == []
          and doc["outcome"] == "completed", outs[0].stderr)
out = run(["compare", "-"], json.dumps({**small, "trajectory": {**lane, "speed": 2.0}}))
doc = json.loads(out.stdout) if out.returncode == 0 else {}
check("compare on a too fast waypoint path: every kind ran, with the wheel warning",
      out.returncode == 0 and len(doc["controllers"]) == 4
      and any("on the right wheel" in w["message"] or "on the left wheel" in w["message"] for w in doc["warnings"]),
      out.stdout[:300] + out.stderr)

out = run(["config", "--trajectory", "waypoints"])
doc = json.loads(out.stdout) if out.returncode == 0 else {}
check("config --trajectory waypoints: the kind's fields on the lane change, a document that runs",
      out.returncode == 0 and doc["trajectory"]["points"][-1] == [6.0, 1.5] and "radius" not in doc["trajectory"]
      and run(["simulate", "-"], json.dumps({**doc, "weights": [0.0] * 17})).returncode == 0, out.stderr)
out = run(["config", "--trajectory", "spiral"])
check("config --trajectory spiral exits 2", out.returncode == 2 and "--trajectory must be one of" in out.stderr, out.stderr)

# Existing kinds: no warnings, and the document of the paper's run keeps radius & co.
out = run(["simulate", "-"], json.dumps({"controller": {"kind": "kanayama"}}))
check("the paper's reference has no warnings", out.returncode == 0 and json.loads(out.stdout)["warnings"] == [])
finish()
