#!/usr/bin/env python3
"""The optimisers side by side at equal budgets, measured with `cdnc optimizers`.

For each setting (the CDNC on line, the paper's; the CDNC off line; Kanayama off line) every
optimiser tunes the default configuration once per seed (1-15 by default) with the same budget,
pso.particles x pso.iterations evaluations a run (off line) or a sample (on line). Prints the
Markdown table of docs/tuning.md ("Optimisers compared") and its verdict; --write replaces the
table in docs/tuning.md between its markers. --save DIR keeps each setting's summary as
DIR/SETTING.json, --load DIR reads them instead of running (the figures are the runs', never typed).

    scripts/optimizer_table.py [--cdnc build/cli/cdnc] [--seeds 1-15] [--optimizers pso,cmaes,xnes,sade]
                               [--threads N] [--save DIR | --load DIR] [--write]
"""
import argparse
import json
import os
import pathlib
import re
import subprocess
import sys

SETTINGS = (
    ("cdnc_online", "CDNC, on line (the paper's)", {}),
    ("cdnc_offline", "CDNC, off line", {"tuning": {"mode": "offline"}}),
    ("kanayama_offline", "Kanayama, off line", {"controller": {"kind": "kanayama"}, "tuning": {"mode": "offline"}}),
)
BEGIN, END = "<!-- optimizer-table -->", "<!-- /optimizer-table -->"
DOC = pathlib.Path(__file__).resolve().parent.parent / "docs" / "tuning.md"


def run(binary, seeds, optimizers, threads, document):
    args = [binary, "optimizers", "--seeds", seeds, "--optimizers", optimizers, *threads, "-"]
    out = subprocess.run(args, input=json.dumps(document), capture_output=True, text=True, timeout=7200)
    if out.returncode != 0:
        sys.exit(f"{' '.join(args)} failed: {out.stderr.strip()}")
    return json.loads(out.stdout)


def fmt(value, digits=3):
    if value is None:
        return "–"
    if abs(value) >= 100:
        return f"{value:.0f}"
    return f"{value:.{digits}f}"


def table(results):
    lines = ["| setting | optimiser | MSE q1 | MSE median | MSE q3 | RMS position, median [cm] | evaluations a run | evaluations/s |",
             "|---|---|---|---|---|---|---|---|"]
    for key, title, _ in SETTINGS:
        if key not in results:
            continue
        for o in results[key]["optimizers"]:
            rms = o["rms_position"]["median"]
            lines.append("| {} | {} | {} | **{}** | {} | {} | {:,.0f} | {:,.0f} |".format(
                title, o["optimizer"], fmt(o["mse"]["q1"]), fmt(o["mse"]["median"]), fmt(o["mse"]["q3"]),
                fmt(rms * 100 if rms is not None else None, 1), o["evaluations"]["median"],
                o["evaluations_per_second"]["median"] or 0))
    return "\n".join(lines)


def verdict(results):
    """Who wins each setting, and whether clearly: its MSE q3 below every other optimiser's q1."""
    out = []
    for key, title, _ in SETTINGS:
        if key not in results:
            continue
        rows = [o for o in results[key]["optimizers"] if o["mse"]["median"] is not None]
        if not rows:
            continue
        rows.sort(key=lambda o: o["mse"]["median"])
        best, rest = rows[0], rows[1:]
        clear = all(o["mse"]["q1"] is None or best["mse"]["q3"] < o["mse"]["q1"] for o in rest)
        pso = next((o for o in rows if o["optimizer"] == "pso"), None)
        text = f"- {title}: lowest median MSE {fmt(best['mse']['median'])} by {best['optimizer']}"
        if pso is not None and best is not pso:
            text += f" (pso {fmt(pso['mse']['median'])})"
        text += "; a clear win (its q3 below every other q1)." if clear and rest else \
            "; not a clear win: the quartiles overlap." if rest else "."
        out.append(text)
    return "\n".join(out)


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--cdnc", default="build/cli/cdnc")
    parser.add_argument("--seeds", default="1-15")
    parser.add_argument("--optimizers", default="pso,cmaes,xnes,sade")
    parser.add_argument("--threads", type=int, default=0)
    parser.add_argument("--save")
    parser.add_argument("--load")
    parser.add_argument("--write", action="store_true", help="replace the table in docs/tuning.md")
    args = parser.parse_args()
    threads = ["--threads", str(args.threads)] if args.threads else []
    results = {}
    for key, _, document in SETTINGS:
        if args.load:
            path = pathlib.Path(args.load) / f"{key}.json"
            if path.exists():
                results[key] = json.loads(path.read_text())
            continue
        results[key] = run(args.cdnc, args.seeds, args.optimizers, threads, document)
        if args.save:
            os.makedirs(args.save, exist_ok=True)
            (pathlib.Path(args.save) / f"{key}.json").write_text(json.dumps(results[key]))
    text = f"{table(results)}\n\n{verdict(results)}"
    if args.write:
        doc = DOC.read_text()
        if BEGIN not in doc or END not in doc:
            sys.exit(f"{DOC} has no {BEGIN} … {END} markers")
        doc = re.sub(re.escape(BEGIN) + ".*?" + re.escape(END), lambda _: f"{BEGIN}\n{text}\n{END}", doc, flags=re.S)
        DOC.write_text(doc)
    print(text)


if __name__ == "__main__":
    main()
