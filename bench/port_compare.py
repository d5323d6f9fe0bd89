#!/usr/bin/env python3
"""Times the scalar port of MODEL.md against the project, as whole processes, alternated.

usage: bench/port_compare.py [--build DIR] [--rounds N] [--threads N] [--seeds N] [--json]

Each round runs, in an order that rotates from round to round,
  (a) port     DIR/bench/cdnc_scalar_port             (one thread, MODEL.md's default run)
  (b) plain    DIR/cli/cdnc tune --threads N PLAIN    (the project on MODEL.md's plain algorithm)
  (c) default  DIR/cli/cdnc tune --threads N {}       (the project's default on-line run)
where PLAIN is the ```json block that docs/tuning.md gives as "MODEL.md's plain algorithm". Wall time
is measured around each process, CPU time (user + system) from the child's own rusage. Prints
the median of the rounds for each, the load average, and each run's MSE (the same every round:
the runs are deterministic). --seeds N also compares the MSE of (a) and (b) over pso.seed 1..N
(not timed). The machine may be shared: read the ratios, and the CPU times, over the seconds.
"""

import argparse
import json
import os
import re
import resource
import statistics
import subprocess
import sys
import tempfile
import time

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))


def plain_configuration(readme_path):
    """The plain-algorithm JSON block of docs/tuning.md's "Extensions to MODEL.md's online tuning"."""
    with open(readme_path, encoding="utf-8") as f:
        text = f.read()
    match = re.search(r"MODEL\.md's plain algorithm is exactly\s*```json\n(.*?)```", text, re.S)
    if not match:
        sys.exit(f"{readme_path}: no ```json block after \"MODEL.md's plain algorithm is exactly\"")
    config = json.loads(match.group(1))
    tuning = config.get("tuning", {})
    expected = {"warmup_iterations": 25, "rescatter": False, "terminal_weight": 0, "discount": 1}
    if any(tuning.get(k) != v for k, v in expected.items()):
        sys.exit(f"{readme_path}: the plain block's tuning is {tuning}, expected {expected}")
    return config


def timed(command):
    """Wall [s], CPU user+system [s] and stdout of one process run (the reaped child's rusage)."""
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    start = time.perf_counter()
    result = subprocess.run(command, capture_output=True)
    wall = time.perf_counter() - start
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    if result.returncode != 0:
        sys.exit(f"{' '.join(command)} exited {result.returncode}: {result.stderr.decode(errors='replace')}")
    cpu = (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime)
    return wall, cpu, result.stdout


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--build", default=os.path.join(ROOT, "build"), help="build directory")
    parser.add_argument("--rounds", type=int, default=5)
    parser.add_argument("--threads", type=int, default=2, help="--threads of cdnc tune")
    parser.add_argument("--seeds", type=int, default=0, help="also compare MSEs over seeds 1..N")
    parser.add_argument("--json", action="store_true", help="print the summary as one JSON line")
    args = parser.parse_args()

    port = os.path.join(args.build, "bench", "cdnc_scalar_port")
    cdnc = os.path.join(args.build, "cli", "cdnc")
    for program in (port, cdnc):
        if not os.access(program, os.X_OK):
            sys.exit(f"{program} not found: cmake --build {args.build} --target cdnc cdnc_scalar_port")
    plain = plain_configuration(os.path.join(ROOT, "docs", "tuning.md"))

    with tempfile.TemporaryDirectory() as tmp:
        plain_path = os.path.join(tmp, "plain.json")
        default_path = os.path.join(tmp, "default.json")
        with open(plain_path, "w") as f:
            json.dump(plain, f)
        with open(default_path, "w") as f:
            f.write("{}\n")
        runs = {
            "port": [port],
            "plain": [cdnc, "tune", "--threads", str(args.threads), plain_path],
            "default": [cdnc, "tune", "--threads", str(args.threads), default_path],
        }
        names = list(runs)
        wall = {n: [] for n in names}
        cpu = {n: [] for n in names}
        mse = {n: set() for n in names}
        loads = [os.getloadavg()]
        for r in range(args.rounds):
            for i in range(len(names)):
                name = names[(r + i) % len(names)]
                w, c, out = timed(runs[name])
                wall[name].append(w)
                cpu[name].append(c)
                mse[name].add(json.loads(out)["mse"])
            loads.append(os.getloadavg())

        seeds = {}
        if args.seeds:
            for seed in range(1, args.seeds + 1):
                seeded = json.loads(json.dumps(plain))
                seeded.setdefault("pso", {})["seed"] = seed
                seeded_path = os.path.join(tmp, f"plain-{seed}.json")
                with open(seeded_path, "w") as f:
                    json.dump(seeded, f)
                _, _, port_out = timed([port, "--seed", str(seed)])
                _, _, plain_out = timed([cdnc, "tune", "--threads", str(args.threads), seeded_path])
                seeds[seed] = (json.loads(port_out)["mse"], json.loads(plain_out)["mse"])

    summary = {
        "rounds": args.rounds,
        "threads": args.threads,
        "load_average_1min": [round(l[0], 2) for l in loads],
        "runs": {
            n: {
                "wall_s": statistics.median(wall[n]),
                "cpu_s": statistics.median(cpu[n]),
                "wall_s_all": [round(x, 4) for x in wall[n]],
                "cpu_s_all": [round(x, 4) for x in cpu[n]],
                "mse": sorted(mse[n]),
            }
            for n in names
        },
    }
    if seeds:
        summary["seeds"] = {str(s): {"port": a, "plain": b} for s, a, b in ((s, *v) for s, v in seeds.items())}
    if args.json:
        print(json.dumps(summary))
        return

    print(f"{args.rounds} rounds, alternated; 1-min load average {summary['load_average_1min']}")
    print(f"{'run':<8} {'wall [s]':>9} {'CPU [s]':>9} {'port/run wall':>14} {'port/run CPU':>13}  mse")
    ref = summary["runs"]["port"]
    for n in names:
        s = summary["runs"][n]
        print(f"{n:<8} {s['wall_s']:>9.3f} {s['cpu_s']:>9.3f} {ref['wall_s'] / s['wall_s']:>13.1f}x"
              f" {ref['cpu_s'] / s['cpu_s']:>12.1f}x  {', '.join(f'{m:.6g}' for m in s['mse'])}")
    if seeds:
        print("MSE over seeds (port / project plain):")
        for seed, (a, b) in seeds.items():
            print(f"  seed {seed:>2}: {a:.4f} / {b:.4f}")
        ports = [a for a, _ in seeds.values()]
        plains = [b for _, b in seeds.values()]
        print(f"  median: {statistics.median(ports):.4f} / {statistics.median(plains):.4f};"
              f" worst: {max(ports):.4f} / {max(plains):.4f}")


if __name__ == "__main__":
    main()
