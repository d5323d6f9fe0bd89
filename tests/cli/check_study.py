"""End-to-end checks of `cdnc study` and `cdnc study-summary`: the JSON Lines, byte-identical
output for any thread count and any sharding, the summary recomputed independently here (NumPy's
default percentile, Spearman on average ranks), exit 2 naming the field, and the progress bar
only on a terminal."""
import json
import math
import os
import pty
import subprocess
import sys

sys.dont_write_bytecode = True  # keep the source tree clean
sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from harness import CDNC, check, finish, run  # noqa: E402


METRICS = ["mse", "rms_position", "max_position", "rms_heading", "iae_position", "effort", "saturated",
           "wheel_limited"]
STUDY = {
    "base": {"controller": {"kind": "kanayama"}, "trajectory": {"duration": 24}},
    "trials": 41, "seed": 5,
    "variations": [{"field": "robot.mass", "uniform": [7, 13]},
                   {"field": "robot.inertia", "normal": [0.34, 0.15]},
                   {"field": "initial_pose.theta", "uniform": [-0.5, 0.5]},
                   {"field": "disturbance.amplitude", "choice": [0, 0.05]}],
    "failure": {"rms_position": 0.05},
}
text = json.dumps(STUDY)

outs = [run(["study", *threads, "-"], text) for threads in ([], ["--threads", "1"], ["--threads", "3"])]
check("study exits 0", all(o.returncode == 0 for o in outs), outs[0].stderr)
check("study output is byte-identical for default, 1 and 3 threads", len({o.stdout for o in outs}) == 1)
check("study is silent on stderr when stderr is not a terminal", all(o.stderr == "" for o in outs),
      outs[0].stderr)
whole = outs[0].stdout
lines = whole.splitlines()
trials = [json.loads(line) for line in lines]
check("one line per trial, in trial order", [t["trial"] for t in trials] == list(range(41)))
check("each line is {trial, values, outcome, failed, metrics}, keys in that order",
      all(list(t) == ["trial", "values", "outcome", "failed", "metrics"] for t in trials), lines[0])
check("values name the varied fields in the study's order",
      all(list(t["values"]) == [v["field"] for v in STUDY["variations"]] for t in trials))
check("values lie in their distributions",
      all(7 <= t["values"]["robot.mass"] <= 13 and t["values"]["robot.inertia"] > 0
          and -0.5 <= t["values"]["initial_pose.theta"] <= 0.5
          and t["values"]["disturbance.amplitude"] in (0, 0.05) for t in trials))
check("metrics are the scorecard", all(list(t["metrics"]) == METRICS for t in trials))
check("failed = diverged or rms_position above 0.05",
      all(t["failed"] == (t["outcome"] == "diverged" or (t["metrics"]["rms_position"] or 0) > 0.05)
          for t in trials))
check("the study has both failed and passing trials (the limit means something)",
      0 < sum(t["failed"] for t in trials) < 41, sum(t["failed"] for t in trials))
check("robot.inertia matters (trials differ)", len({t["metrics"]["mse"] for t in trials}) == 41)

for shards in (2, 3, 7, 50):
    parts = [run(["study", "--shard", f"{i}/{shards}", "--threads", "2", "-"], text) for i in range(shards)]
    ok = all(p.returncode == 0 for p in parts)
    mod_ok = ok and all(all(json.loads(line)["trial"] % shards == i for line in p.stdout.splitlines())
                        for i, p in enumerate(parts))
    merged = sorted((line for p in parts for line in p.stdout.splitlines()), key=lambda l: json.loads(l)["trial"])
    check(f"{shards} shards: shard I holds the trials = I mod {shards}", mod_ok, parts[0].stderr)
    check(f"{shards} shards merged by trial are byte-identical to the whole study",
          "".join(line + "\n" for line in merged) == whole)
# The merge step of deploy/slurm/merge.sbatch and the README: sort -t: -k2,2n.
parts = [run(["study", "--shard", f"{i}/4", "-"], text).stdout for i in range(4)]
sorted_out = subprocess.run(["sort", "-t:", "-k2,2n", "-s"], input="".join(parts), capture_output=True, text=True,
                            env={**os.environ, "LC_ALL": "C"}).stdout
check("the documented merge (sort -t: -k2,2n) restores the whole study", sorted_out == whole)

# Tuned trials (tune: true): each trial tunes afresh; still the same bytes for any threads/shards.
TUNED = {"base": {"controller": {"kind": "ramsete"}, "trajectory": {"duration": 6},
                  "tuning": {"mode": "offline"}, "pso": {"particles": 4, "iterations": 3}},
         "trials": 9, "seed": 2, "tune": True,
         "variations": [{"field": "robot.inertia", "uniform": [0.2, 0.5]}]}
tuned_text = json.dumps(TUNED)
tuned = [run(["study", "--threads", t, "-"], tuned_text) for t in ("1", "2")]
check("tuned study exits 0 and is byte-identical for 1 and 2 threads",
      all(o.returncode == 0 for o in tuned) and tuned[0].stdout == tuned[1].stdout and len(tuned[0].stdout.splitlines()) == 9,
      tuned[0].stderr)
tuned_parts = [run(["study", "--shard", f"{i}/2", "--threads", "2", "-"], tuned_text).stdout for i in range(2)]
tuned_merged = sorted((l for p in tuned_parts for l in p.splitlines()), key=lambda l: json.loads(l)["trial"])
check("tuned study: 2 shards merged are byte-identical to the whole", "".join(l + "\n" for l in tuned_merged) == tuned[0].stdout)
check("tuned trials differ with the plant's inertia",
      len({json.loads(l)["metrics"]["mse"] for l in tuned[0].stdout.splitlines()}) == 9)

# ---- summary, recomputed here ---------------------------------------------------------------


def percentile(sorted_values, p):
    h = (len(sorted_values) - 1) * p
    lo = math.floor(h)
    hi = min(lo + 1, len(sorted_values) - 1)
    return sorted_values[lo] + (h - lo) * (sorted_values[hi] - sorted_values[lo])


def ranks(values):
    order = sorted(range(len(values)), key=lambda i: values[i])
    r = [0.0] * len(values)
    i = 0
    while i < len(order):
        j = i
        while j + 1 < len(order) and values[order[j + 1]] == values[order[i]]:
            j += 1
        for k in range(i, j + 1):
            r[order[k]] = (i + j) / 2 + 1
        i = j + 1
    return r


def spearman(a, b):
    ra, rb = ranks(a), ranks(b)
    ma, mb = sum(ra) / len(ra), sum(rb) / len(rb)
    sab = sum((x - ma) * (y - mb) for x, y in zip(ra, rb))
    saa = sum((x - ma) ** 2 for x in ra)
    sbb = sum((y - mb) ** 2 for y in rb)
    return None if saa == 0 or sbb == 0 else sab / math.sqrt(saa * sbb)


out = run(["study-summary"], whole)
check("study-summary exits 0", out.returncode == 0, out.stderr)
summary = json.loads(out.stdout) if out.returncode == 0 else {}
check("summary has trials, failed, metrics, sensitivity",
      list(summary) == ["trials", "failed", "metrics", "sensitivity"], list(summary))
check("summary counts trials and failures", summary.get("trials") == 41
      and summary.get("failed") == sum(t["failed"] for t in trials))


def close(a, b):
    return a is None and b is None or (a is not None and b is not None and abs(a - b) <= 1e-9 * max(1, abs(b)))


for name in METRICS:
    values = sorted(t["metrics"][name] for t in trials if t["metrics"][name] is not None)
    got = summary["metrics"][name]
    n = len(values)
    mean = sum(values) / n
    sd = math.sqrt(sum((v - mean) ** 2 for v in values) / (n - 1))
    expected = {"count": n, "mean": mean, "sd": sd, "min": values[0], "p5": percentile(values, 0.05),
                "p50": percentile(values, 0.5), "p95": percentile(values, 0.95), "max": values[-1]}
    check(f"summary of {name}: count mean sd min p5 p50 p95 max",
          list(got) == list(expected) and all(close(got[k], expected[k]) for k in expected), (got, expected))
for variation in STUDY["variations"]:
    field = variation["field"]
    for name in METRICS:
        pairs = [(t["values"][field], t["metrics"][name]) for t in trials if t["metrics"][name] is not None]
        expected = spearman([p[0] for p in pairs], [p[1] for p in pairs])
        got = summary["sensitivity"][field][name]
        if not close(got, expected):
            check(f"spearman {field} ~ {name}", False, (got, expected))
            break
    else:
        check(f"spearman of {field} with every metric (average ranks for ties)", True)
check("the summary of the merged shards equals the summary of the whole study",
      run(["study-summary"], sorted_out).stdout == out.stdout)
out = run(["study-summary"], whole + "{\"trial\": 1}\n")
check("study-summary of a bad line exits 2 naming the line", out.returncode == 2 and "line 42" in out.stderr,
      out.stderr)

# ---- bad documents --------------------------------------------------------------------------


def with_(path, value):
    doc = json.loads(text)
    node = doc
    for key in path[:-1]:
        node = node[key]
    node[path[-1]] = value
    return doc


BAD = [
    (["study", "-"], with_(["variations", 2, "field"], "robot.colour"), "variations[2].field must be one of"),
    (["study", "-"], with_(["variations", 1, "field"], "robot.mass"), "variations[1].field: robot.mass is already varied"),
    (["study", "-"], with_(["variations", 0, "uniform"], [-1, 2]), "variations[0].uniform: low -1 is outside"),
    (["study", "-"], with_(["variations", 1, "normal"], [0.34]), "variations[1].normal must be [mean, sd]"),
    (["study", "-"], with_(["trials"], 0), "trials must be between 1 and 100000, got 0"),
    (["study", "-"], with_(["trials"], 100001), "trials must be between 1 and 100000"),
    (["study", "-"], with_(["failure"], {"speed": 1}), "failure.speed: speed is not a metric"),
    (["study", "-"], with_(["tune"], "yes"), "tune must be true or false"),
    (["study", "-"], with_(["base", "pso"], {"particles": 0}), "base.pso.particles must be between 1 and 1000"),
    (["study", "-"], with_(["base", "weights"], [1, 2]), "base.weights must have 5 values"),
    (["study", "-"], with_(["colour"], 1), "colour is not a field of a study"),
    (["study", "-"], {"trials": 3}, "base is missing"),
    (["study", "--shard", "3/3", "-"], STUDY, "--shard must be I/N with 0 <= I < N"),
    (["study", "--shard", "x", "-"], STUDY, "--shard must be I/N"),
    (["study", "--threads", "0", "-"], STUDY, "--threads must be an integer"),
    (["study"], None, "study needs FILE or -"),
]
for args, body, message in BAD:
    out = run(args, json.dumps(body) if body is not None else "")
    check(f"{' '.join(args)} -> exit 2, '{message}'",
          out.returncode == 2 and message in out.stderr and out.stdout == "",
          f"exit {out.returncode}, stderr {out.stderr[:300]!r}")

# ---- the progress bar, on a terminal only ---------------------------------------------------
master, slave = pty.openpty()
proc = subprocess.Popen([CDNC, "study", "-"], stdin=subprocess.PIPE, stdout=subprocess.PIPE, stderr=slave)
os.close(slave)
stdout, _ = proc.communicate(text.encode(), timeout=300)
bar = b""
while True:
    try:
        chunk = os.read(master, 65536)
    except OSError:
        break
    if not chunk:
        break
    bar += chunk
os.close(master)
check("on a terminal, stderr shows a progress bar ending at 41/41", b"41/41" in bar and b"#" in bar, bar[-200:])
check("the progress bar leaves stdout unchanged", stdout.decode() == whole)

finish()
