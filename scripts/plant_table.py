#!/usr/bin/env python3
"""The four controller kinds on the real plants of docs/plant.md, measured by `cdnc compare`.

Each plant is a `plant` section over the default configuration (the paper's path, 120 s); every
kind runs as `cdnc compare` runs it on line: the CDNC, Kanayama and RAMSETE tuned on line by the
swarm (which predicts with the nominal model), the MPC with its default weights (planning with the
nominal model). Every figure is the real robot's.

    scripts/plant_table.py [--cdnc build/cli/cdnc] table        the scorecard, as Markdown
    scripts/plant_table.py [--cdnc ...] latency [--sample-time 0.4] [--json OUT]
                                    RMS position against sensing latency 0 ... 0.4 s, every kind
    scripts/plant_table.py figure IN.json [IN2.json] OUT.png   draws the latency sweeps

docs/plant.md's tables are this script's output, pasted between its markers; tests/docs checks
that they still are (--check FILE).
"""
import argparse
import concurrent.futures
import json
import math
import subprocess
import sys

REALISTIC = {"substeps": 20, "sensing": {"latency": 0.1, "position_noise": 0.01, "heading_noise": 0.02},
             "actuator": {"time_constant": 0.05}, "robot": {"mass": 12.0, "inertia": 0.408}}
PLANTS = [
    ("(a) the perfect model", {}),
    ("(b) a realistic robot: 0.1 s sensing latency (on a 0.02 s plant step), 1 cm / 0.02 rad noise, 0.05 s motor lag, 20 % heavier",
     REALISTIC),
    ("(c) MuJoCo, μ = 1", {"engine": "mujoco", "mujoco": {"friction": 1.0}}),
    ("(d) MuJoCo, μ = 0.3", {"engine": "mujoco", "mujoco": {"friction": 0.3}}),
]
KIND_NAMES = {"cdnc": "CDNC (on line)", "kanayama": "Kanayama (on line)", "ramsete": "RAMSETE (on line)",
              "mpc": "MPC (default weights)"}
BEGIN, END = "<!-- plant_table: begin -->", "<!-- plant_table: end -->"


def compare(cdnc, config):
    out = subprocess.run([cdnc, "compare", "--threads", "1", "-"], input=json.dumps(config), text=True,
                         capture_output=True, check=True)
    return {c["kind"]: c for c in json.loads(out.stdout)["controllers"]}


def cm(value):
    return "–" if value is None else "%.1f" % (100 * value)


def table(cdnc, jobs):
    configs = [{"plant": plant} for _, plant in PLANTS]
    with concurrent.futures.ThreadPoolExecutor(jobs) as pool:
        results = list(pool.map(lambda c: compare(cdnc, c), configs))
    lines = ["| plant | kind | MSE | RMS position [cm] | max position [cm] | RMS heading [rad] | effort [N²·m²] |",
             "|---|---|---|---|---|---|---|"]
    for (name, _), result in zip(PLANTS, results):
        for kind in ("cdnc", "kanayama", "ramsete", "mpc"):
            c = result[kind]
            m = c["metrics"]
            mse = "diverged" if c["outcome"] != "completed" else "%.3f" % c["mse"]
            lines.append("| %s | %s | %s | %s | %s | %.3f | %.5f |" % (
                name.split(" ")[0], KIND_NAMES[kind], mse, cm(m["rms_position"]), cm(m["max_position"]),
                m["rms_heading"] or float("nan"), m["effort"]))
    return "\n".join(lines)


def latency_sweep(cdnc, sample_time, jobs):
    latencies = [round(0.04 * i, 2) for i in range(11)]
    # The models' step stays near MODEL.md's 0.04 s; the plant's is 0.01 s at every control rate,
    # so that each latency is on its grid.
    substeps = math.ceil(round(sample_time / 0.04, 9))
    plant_substeps = round(sample_time / 0.01)
    configs = [{"sample_time": sample_time, "substeps": substeps,
                "plant": {"substeps": plant_substeps, "sensing": {"latency": lat}}} for lat in latencies]
    with concurrent.futures.ThreadPoolExecutor(jobs) as pool:
        results = list(pool.map(lambda c: compare(cdnc, c), configs))
    return {"sample_time": sample_time, "latency": latencies,
            "rms_position": {kind: [r[kind]["metrics"]["rms_position"] if r[kind]["outcome"] == "completed"
                                    else None for r in results] for kind in KIND_NAMES}}


def figure(inputs, out):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    fig, axes = plt.subplots(1, len(inputs), figsize=(5.2 * len(inputs), 3.6), squeeze=False, sharey=True)
    colours = {"cdnc": "#1f77b4", "kanayama": "#2ca02c", "ramsete": "#ff7f0e", "mpc": "#9467bd"}
    for ax, path in zip(axes[0], inputs):
        with open(path) as f:
            sweep = json.load(f)
        for kind, values in sweep["rms_position"].items():
            ax.plot(sweep["latency"], [None if v is None else 100 * v for v in values], marker="o",
                    ms=3, label=KIND_NAMES[kind], color=colours[kind])
        ax.set_yscale("log")
        ax.set_xlabel("sensing latency [s]")
        ax.set_title("sample_time %g s" % sweep["sample_time"])
        ax.grid(True, which="both", alpha=0.3)
    axes[0][0].set_ylabel("RMS position after 10 s [cm]")
    axes[0][-1].legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(out, dpi=90)


def check(path, cdnc, jobs):
    with open(path, encoding="utf-8") as f:
        text = f.read()
    quoted = text.split(BEGIN, 1)[1].split(END, 1)[0].strip()
    measured = table(cdnc, jobs)
    if quoted != measured:
        print("%s's plant table drifted from what %s prints; run scripts/plant_table.py table" % (path, cdnc))
        for a, b in zip(quoted.splitlines(), measured.splitlines()):
            if a != b:
                print("  quoted:   " + a + "\n  measured: " + b)
        return 1
    print("the plant table of %s is what %s prints" % (path, cdnc))
    return 0


def main():
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--cdnc", default="build/cli/cdnc")
    parser.add_argument("--jobs", type=int, default=2)
    sub = parser.add_subparsers(dest="what", required=True)
    sub.add_parser("table")
    lat = sub.add_parser("latency")
    lat.add_argument("--sample-time", type=float, default=0.4)
    lat.add_argument("--json")
    fig = sub.add_parser("figure")
    fig.add_argument("paths", nargs="+")
    chk = sub.add_parser("check")
    chk.add_argument("doc")
    args = parser.parse_args()
    if args.what == "table":
        print(table(args.cdnc, args.jobs))
    elif args.what == "latency":
        sweep = latency_sweep(args.cdnc, args.sample_time, args.jobs)
        text = json.dumps(sweep, indent=1)
        if args.json:
            with open(args.json, "w") as f:
                f.write(text + "\n")
        else:
            print(text)
    elif args.what == "figure":
        figure(args.paths[:-1], args.paths[-1])
    else:
        sys.exit(check(args.doc, args.cdnc, args.jobs))


if __name__ == "__main__":
    main()
