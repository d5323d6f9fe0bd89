#!/usr/bin/env python3
"""The on-line tuner's quality, variant by variant, on the default configuration (docs/tuning.md).

Each variant is a JSON overlay on the default configuration (its `tuning` and `pso` fields); each
is tuned with `cdnc tune --threads 1` for every pso.seed given. Prints one Markdown row per
variant: median and worst MSE and median RMS position error after 10 s over seeds 1-10 (the
issue's targets) and over all seeds, and the cost in fitness evaluations (each one predicts at
most H samples; a prediction stops early once it cannot beat its particle's best).

    scripts/tuning_table.py [--cdnc build/cli/cdnc] [--seeds 1-40] [--jobs 1] [--variant NAME ...]
"""
import argparse
import concurrent.futures
import json
import statistics
import subprocess
import sys

MODEL_BOX = {"lower": [-3.0] * 15 + [0.0, 0.0], "upper": [3.0] * 15 + [0.99, 0.99]}  # MODEL.md
TORQUE_BOX = {"lower": [-3.0] * 9 + [-1.0] * 6 + [0.0, 0.0],                      # the default
              "upper": [3.0] * 9 + [1.0] * 6 + [0.99, 0.99]}


def variant(box, **tuning):
    base = {"warmup_iterations": 375, "rescatter": True, "terminal_weight": 0, "discount": 1,
            "first_weight": 1, "horizon_cost_weights": [1, 1, 1, 1, 1], "cost_weights": [1, 1, 1, 1, 1]}
    return {"pso": dict(box), "tuning": {**base, **tuning}}


PATH = [50, 50, 5, 1, 1]  # horizon_cost_weights: the path's terms up, the wheels' as eq. 21


# name → (description, overlay). Every overlay sets every field that differs between rows, so a
# row means the same whatever the defaults are.
VARIANTS = {
    "plain": ("MODEL.md's plain algorithm (warm-up 25, no rescatter, ±3 box)",
              variant(MODEL_BOX, warmup_iterations=25, rescatter=False)),
    "issue8": ("+ warm-up 375, rescatter (issue 8's default)", variant(MODEL_BOX)),
    "cw10": ("issue 8 + cost_weights 10, 10, 1, 1, 1", variant(MODEL_BOX, cost_weights=[10, 10, 1, 1, 1])),
    "T200": ("issue 8 + terminal_weight 200", variant(MODEL_BOX, terminal_weight=200)),
    "g0.9": ("issue 8 + discount 0.9", variant(MODEL_BOX, discount=0.9)),
    "box": ("issue 8 + output weights in ±1", variant(TORQUE_BOX)),
    "box-T200": ("± 1 box + terminal_weight 200", variant(TORQUE_BOX, terminal_weight=200)),
    "box-T200-g0.9": ("± 1 box + terminal_weight 200 + discount 0.9", variant(TORQUE_BOX, terminal_weight=200, discount=0.9)),
    "box-T1000-g0.9": ("± 1 box + terminal_weight 1000 + discount 0.9", variant(TORQUE_BOX, terminal_weight=1000, discount=0.9)),
    "issue12": ("± 1 box + terminal_weight 500 + discount 0.95 (issue 12's swarm-series default)",
                variant(TORQUE_BOX, terminal_weight=500, discount=0.95)),
    "fw5": ("issue12 + first_weight 5", variant(TORQUE_BOX, terminal_weight=500, discount=0.95, first_weight=5)),
    "fw20": ("issue12 + first_weight 20", variant(TORQUE_BOX, terminal_weight=500, discount=0.95, first_weight=20)),
    "fw20-path": ("issue12 + first_weight 20 + horizon_cost_weights 50, 50, 5, 1, 1",
                  variant(TORQUE_BOX, terminal_weight=500, discount=0.95, first_weight=20, horizon_cost_weights=PATH)),
    "g0.9-path": ("issue12 + discount 0.9 + horizon_cost_weights 50, 50, 5, 1, 1",
                  variant(TORQUE_BOX, terminal_weight=500, discount=0.9, horizon_cost_weights=PATH)),
    "fw20-g0.9": ("issue12 + first_weight 20 + discount 0.9",
                  variant(TORQUE_BOX, terminal_weight=500, discount=0.9, first_weight=20)),
    "default": ("± 1 box + terminal_weight 500 + discount 0.9 + first_weight 20 + horizon_cost_weights "
                "50, 50, 5, 1, 1 (the default)", {}),
}


def cdnc(binary, document):
    out = subprocess.run([binary, "tune", "--threads", "1", "-"], input=json.dumps(document),
                         capture_output=True, text=True, timeout=900)
    if out.returncode != 0:
        sys.exit(f"cdnc tune failed: {out.stderr.strip()}")
    return json.loads(out.stdout)


def merge(base, overlay):
    merged = json.loads(json.dumps(base))
    for key, value in overlay.items():
        if isinstance(value, dict):
            merged[key] = merge(merged.get(key, {}), value)
        else:
            merged[key] = value
    return merged


def seeds(text):
    first, _, last = text.partition("-")
    return list(range(int(first), int(last or first) + 1))


def evaluations(config, samples):
    """Fitness evaluations of one online run: the re-scoring at each sample, then the moves."""
    particles = config.get("pso", {}).get("particles", 20)
    iterations = config.get("pso", {}).get("iterations", 25)
    warmup = config.get("tuning", {})["warmup_iterations"]
    return particles * (samples + warmup + (samples - 1) * iterations)


def summary(rows):
    mse = [r["mse"] for r in rows]
    rms = [r["metrics"]["rms_position"] for r in rows]
    return statistics.median(mse), max(mse), statistics.median(rms) * 100, max(rms) * 100


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--cdnc", default="build/cli/cdnc")
    parser.add_argument("--seeds", default="1-40", type=seeds)
    parser.add_argument("--jobs", type=int, default=1, help="runs at once (1 thread each)")
    parser.add_argument("--variant", nargs="*", default=list(VARIANTS),
                        help="names from VARIANTS, or NAME=JSON for an ad-hoc overlay")
    parser.add_argument("--per-seed", action="store_true", help="also print each seed's MSE")
    args = parser.parse_args()

    given = f"{args.seeds[0]}–{args.seeds[-1]}"
    print(f"| variant | seeds 1–10: median MSE | worst | median RMS pos. [cm] | seeds {given}: median MSE "
          "| worst | median RMS pos. [cm] | worst RMS pos. [cm] | evaluations per run |")
    print("|---|---:|---:|---:|---:|---:|---:|---:|---:|")
    for spec in args.variant:
        if "=" in spec:
            name, _, text = spec.partition("=")
            description, overlay = name, json.loads(text)
        else:
            name, (description, overlay) = spec, VARIANTS[spec]
        with concurrent.futures.ThreadPoolExecutor(args.jobs) as pool:
            docs = list(pool.map(lambda s: cdnc(args.cdnc, merge(overlay, {"pso": {"seed": s}})), args.seeds))
        # Evaluations from the configuration the CLI resolved (defaults filled in).
        resolved = json.loads(subprocess.run([args.cdnc, "config"], capture_output=True, text=True).stdout)
        cost = evaluations(merge(resolved, overlay), len(docs[0]["samples"]["t"]))
        first = [d for s, d in zip(args.seeds, docs) if s <= 10]
        b = summary(docs)
        # Without any of seeds 1-10 (e.g. --seeds 41-80, the check on unseen seeds) those cells are empty.
        a = f"{summary(first)[0]:.3f} | {summary(first)[1]:.3f} | {summary(first)[2]:.1f}" if first else "– | – | –"
        print(f"| {description} | {a} | {b[0]:.3f} | {b[1]:.3f} | "
              f"{b[2]:.1f} | {b[3]:.1f} | {cost:,} |", flush=True)
        if args.per_seed:
            print("  " + " ".join(f"{s}:{d['mse']:.3f}/{d['metrics']['rms_position'] * 100:.0f}"
                                  for s, d in zip(args.seeds, docs)), file=sys.stderr)


if __name__ == "__main__":
    main()
