#!/usr/bin/env python3
"""The controllers side by side on the default configuration, measured with the cdnc CLI.

For each kind: its textbook gains (seed-free; the CDNC has none; mpc: its default weights), then
`cdnc compare` tuned offline and online for pso.seed 1..5 (online, compare runs mpc with its
default weights, the row above, so it has no online row). Each figure is the median over the seeds, taken per
figure. Prints a Markdown table (docs/controllers.md's) and, with --json FILE, the raw documents.

    scripts/controller_table.py [--cdnc build/cli/cdnc] [--seeds 1-5] [--threads N] [--json FILE]
"""
import argparse
import json
import statistics
import subprocess
import sys

KINDS = ("cdnc", "kanayama", "ramsete", "mpc")
UNTUNED = {"kanayama": "textbook gains", "ramsete": "textbook gains", "mpc": "default weights"}
FIGURES = (("mse", "MSE", "{:.3f}"), ("rms_position", "RMS position [cm]", "{:.1f}"),
           ("max_position", "max position [cm]", "{:.1f}"), ("effort", "effort [N²·m²]", "{:.4f}"))
CENTIMETRES = {"rms_position", "max_position"}


def cdnc(binary, args, document):
    out = subprocess.run([binary, *args, "-"], input=json.dumps(document), capture_output=True, text=True,
                         timeout=900)
    if out.returncode != 0:
        sys.exit(f"cdnc {' '.join(args)} failed: {out.stderr.strip()}")
    return json.loads(out.stdout)


def seeds(text):
    first, _, last = text.partition("-")
    return list(range(int(first), int(last or first) + 1))


def cell(values, key, fmt):
    values = [v for v in values if v is not None]
    if not values:
        return "–"
    value = statistics.median(values)
    return fmt.format(value * 100 if key in CENTIMETRES else value)


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--cdnc", default="build/cli/cdnc")
    parser.add_argument("--seeds", default="1-5", type=seeds)
    parser.add_argument("--threads", type=int, default=0)
    parser.add_argument("--json", help="also write every document measured to this file")
    args = parser.parse_args()
    threads = ["--threads", str(args.threads)] if args.threads else []

    rows = {}  # (kind, setting) -> list of metrics documents
    raw = {"textbook": {}, "offline": {}, "online": {}}
    for kind in KINDS[1:]:
        doc = cdnc(args.cdnc, ["simulate"], {"controller": {"kind": kind}})
        rows[(kind, UNTUNED[kind])] = [doc["metrics"]]
        raw["textbook"][kind] = doc["metrics"]
    for mode in ("offline", "online"):
        for seed in args.seeds:
            doc = cdnc(args.cdnc, ["compare", *threads], {"tuning": {"mode": mode}, "pso": {"seed": seed}})
            raw[mode][seed] = doc["controllers"]
            for entry in doc["controllers"]:
                if entry["kind"] == "mpc" and mode == "online":
                    continue  # MPC with its default weights: the untuned row
                rows.setdefault((entry["kind"], f"tuned {mode}"), []).append(entry["metrics"])
            print(f"{mode} seed {seed}: " + ", ".join(f"{e['kind']} {e['mse']:.4f}" for e in doc["controllers"]),
                  file=sys.stderr)

    label = f"seeds {args.seeds[0]}–{args.seeds[-1]}" if len(args.seeds) > 1 else f"seed {args.seeds[0]}"
    print("| controller | setting | " + " | ".join(name for _, name, _ in FIGURES) + " |")
    print("|---|---|" + "---:|" * len(FIGURES))
    for kind in KINDS:
        for setting in ("textbook gains", "default weights", "tuned offline", "tuned online"):
            metrics = rows.get((kind, setting))
            if metrics is None:
                continue
            shown = setting if setting in UNTUNED.values() else f"{setting}, median of {label}"
            print(f"| {kind} | {shown} | " +
                  " | ".join(cell([m[key] for m in metrics], key, fmt) for key, _, fmt in FIGURES) + " |")
    if args.json:
        with open(args.json, "w") as out:
            json.dump(raw, out, indent=1)


if __name__ == "__main__":
    main()
