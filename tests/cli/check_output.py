"""The CLI fails loudly: a write to a full stdout (/dev/full) is exit status 1 with a message on
stderr, for every command; usage errors name the missing value or the unreadable file."""
import json
import os
import subprocess
import sys
import tempfile

sys.dont_write_bytecode = True  # keep the source tree clean
sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from harness import CDNC, check, finish, run  # noqa: E402


def to_full(args, stdin=""):
    """Runs cdnc with stdout on /dev/full (every write there fails with ENOSPC)."""
    with open("/dev/full", "w") as full:
        return subprocess.run([CDNC, *args], input=stdin, stdout=full, stderr=subprocess.PIPE,
                              text=True, timeout=300)


small = {"trajectory": {"duration": 2}, "pso": {"particles": 3, "iterations": 2, "seed": 1},
         "tuning": {"mode": "offline"}}
study = {"base": {"controller": {"kind": "kanayama"}, "trajectory": {"duration": 2}}, "trials": 3,
         "variations": [{"field": "robot.mass", "uniform": [9, 11]}]}
trial_lines = run(["study", "-"], json.dumps(study)).stdout
cases = [
    (["config"], ""),
    (["config", "--kind", "ramsete"], ""),
    (["--help"], ""),
    (["--version"], ""),
    (["simulate", "-"], json.dumps({"controller": {"kind": "kanayama"}, "trajectory": {"duration": 2}})),
    (["tune", "-"], json.dumps(small)),
    (["compare", "-"], json.dumps(small)),
    (["study", "-"], json.dumps(study)),
    (["study-summary"], trial_lines),
    # Enough lines to fill the output buffer: the write fails while the study runs, not at exit.
    (["study", "-"], json.dumps({**study, "trials": 3000})),
]
for args, stdin in cases:
    out = to_full(args, stdin)
    check(f"cdnc {' '.join(args)} >/dev/full -> exit 1 naming stdout", out.returncode == 1
          and "cannot write the output to stdout: No space left on device" in out.stderr,
          f"{out.returncode} {out.stderr}")

with tempfile.NamedTemporaryFile("w", suffix=".csv") as points:
    points.write("x,y\n0,0\n2,0\n3,1\n")
    points.flush()
    for speed in ("-1", "0"):
        out = run(["path", "--speed", speed, points.name])
        first = out.stderr.splitlines()[0] if out.stderr else ""
        check(f"path --speed {speed} names the speed first, not an infinite duration",
              out.returncode == 2 and "speed" in first and "inf" not in out.stderr, out.stderr)
    out = to_full(["path", points.name])
    check("cdnc path >/dev/full -> exit 1 with the errno text", out.returncode == 1
          and "cannot write the output to stdout: No space left on device" in out.stderr,
          f"{out.returncode} {out.stderr}")

out = run(["--version"])
check("--version prints the version", out.returncode == 0 and out.stdout.startswith("cdnc ")
      and out.stdout.strip().split(" ")[1].count(".") == 2, out.stdout + out.stderr)

out = run(["config", "--kind"])
check("config --kind without a value names it", out.returncode == 2
      and "--kind needs a value (cdnc, kanayama, ramsete or mpc)" in out.stderr, out.stderr)
out = run(["config", "--kind=nope"])
check("config --kind=nope names the kinds", out.returncode == 2 and "--kind" in out.stderr
      and "kanayama" in out.stderr, out.stderr)
out = run(["tune", "--threads"])
check("tune --threads without a value names it", out.returncode == 2
      and "--threads needs a value" in out.stderr, out.stderr)
with tempfile.TemporaryDirectory() as directory:
    out = run(["tune", directory])
    check("tune DIR says it is a directory, not malformed JSON", out.returncode == 2
          and f"cannot read {directory}: it is a directory" in out.stderr
          and "malformed" not in out.stderr, out.stderr)
out = run(["simulate", "/nonexistent/config.json"])
check("simulate MISSING names the file", out.returncode == 2
      and "cannot read /nonexistent/config.json: No such file or directory" in out.stderr, out.stderr)

finish()
