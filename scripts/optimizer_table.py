#!/usr/bin/env python3
"""The optimisers side by side at equal budgets, measured with `cdnc optimizers`.

For each setting (the CDNC on line, the paper's; the CDNC off line; Kanayama off line; MPC off
line at a reduced budget) every optimiser tunes the default configuration once per seed (1-15 by
default; MPC too, at 100 evaluations, see MPC_EVALUATIONS) with the same budget, pso.particles x
pso.iterations evaluations a run (off line) or a sample (on line), or the setting's
tuning.evaluations. Prints the Markdown table of docs/tuning.md ("Optimisers compared") and its
verdict. The summaries behind docs/tuning.md are docs/data/optimizers-SETTING.json (--save DATA
writes them, --load DATA reads them instead of running: the figures are the runs', never typed).
The overhead table ("Overhead") is build/bench/cdnc_optimizer_bench's output, kept in
docs/data/optimizer-bench.txt (--bench BINARY runs it, 5 runs, and saves it).

    scripts/optimizer_table.py [--cdnc build/cli/cdnc] [--seeds 1-15] [--optimizers pso,cmaes,xnes,sade]
                               [--threads N] [--only SETTING,...] [--save DIR | --load DIR] [--write]
    scripts/optimizer_table.py --bench build/bench/cdnc_optimizer_bench [--write]
    scripts/optimizer_table.py --xnes [--write]         xNES's settings: tried on 101-110, checked on 201-215
    scripts/optimizer_table.py --check [--cdnc build/cli/cdnc]

--write replaces the tables in docs/tuning.md between their markers. --check (tests/docs,
docs.optimizers) fails unless both tables are what the stored data render, and unless each
setting's first seed, run again with this build, ends every optimiser on a final MSE that the
stored summary holds (bit for bit).
"""
import argparse
import json
import os
import pathlib
import re
import subprocess
import sys

# MPC's episodes are scalar solves (about 0.1 s each here, none stopped early for a pagmo
# candidate): the full budget of 520 a run on 15 seeds and 4 optimisers would take over an hour on this
# machine, so its row runs at a reduced budget, the same for every optimiser.
MPC_EVALUATIONS = 100
MPC_SEEDS = "1-15"
SETTINGS = (
    ("cdnc_online", "CDNC, on line (the paper's)", {}, None),
    ("cdnc_offline", "CDNC, off line", {"tuning": {"mode": "offline"}}, None),
    ("kanayama_offline", "Kanayama, off line", {"controller": {"kind": "kanayama"}, "tuning": {"mode": "offline"}}, None),
    ("mpc_offline", f"MPC, off line (reduced: {MPC_EVALUATIONS} evaluations, seeds {MPC_SEEDS})",
     {"controller": {"kind": "mpc"}, "tuning": {"mode": "offline", "evaluations": MPC_EVALUATIONS}}, MPC_SEEDS),
)
BEGIN, END = "<!-- optimizer-table -->", "<!-- /optimizer-table -->"
BENCH_BEGIN, BENCH_END = "<!-- optimizer-overhead -->", "<!-- /optimizer-overhead -->"
ROOT = pathlib.Path(__file__).resolve().parent.parent
DOC = ROOT / "docs" / "tuning.md"
DATA = ROOT / "docs" / "data"
BENCH_DATA = DATA / "optimizer-bench.txt"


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
    for key, title, _, _ in SETTINGS:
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
    for key, title, _, _ in SETTINGS:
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


# xNES's defaults (docs/tuning.md, "xNES's defaults"): the settings tried on line on seeds
# 101-110 (never the table's), and pagmo's own values against the chosen ones on seeds 201-215.
XNES_DATA = DATA / "xnes-defaults.json"
XNES_BEGIN, XNES_END = "<!-- xnes-defaults -->", "<!-- /xnes-defaults -->"
XNES_PAGMO = {"sigma0": -1, "eta_mu": -1, "eta_sigma": -1, "eta_b": -1}
XNES_TRIED = [{"sigma0": -1, "eta_mu": -1, "eta_sigma": -1, "eta_b": -1}] + [
    {"sigma0": s0, "eta_mu": -1, "eta_sigma": -1, "eta_b": -1} for s0 in (0.05, 0.1, 0.2)] + [
    {"sigma0": s0, "eta_mu": em, "eta_sigma": es, "eta_b": eb}
    for s0 in (0.05, 0.1, 0.2) for es in (0.005, 0.01, 0.02) for eb in (0.001, 0.002, 0.005) for em in (1.0, 0.5, 0.25)
    if not (s0 == 0.05 and es == 0.005) and not (s0 == 0.2 and (es == 0.02 or eb == 0.005))
    and not (es == 0.005 and eb == 0.005) and not (em == 0.25 and s0 == 0.05) and not (em == 1.0 and es == 0.005)
    and not (em == 1.0 and s0 == 0.2)]


def xnes_median(binary, threads, seeds, document, xnes, optimizers="xnes"):
    doc = json.loads(json.dumps(document))
    if xnes is not None:
        doc.setdefault("tuning", {})["xnes"] = xnes
    return {o["optimizer"]: o["mse"]["median"] for o in run(binary, seeds, optimizers, threads, doc)["optimizers"]}


def xnes_runs(binary, threads):
    tried = [{"xnes": x, "median": xnes_median(binary, threads, "101-110", {}, x)["xnes"]} for x in XNES_TRIED]
    checked = []
    for key, title, document, _ in SETTINGS[:3]:
        row = {"setting": title, **{f"xnes {name}": xnes_median(binary, threads, "201-215", document, x)["xnes"]
                                    for name, x in (("pagmo", XNES_PAGMO), ("defaults", None))}}
        row.update(xnes_median(binary, threads, "201-215", document, None, "pso,cmaes,sade"))
        checked.append(row)
    return {"tried": tried, "checked": checked}


def xnes_table(data):
    rows = sorted(data["tried"], key=lambda r: r["median"])
    auto = lambda v: "auto" if v == -1 else f"{v:g}"
    lines = ["On line, seeds 101–110, median MSE of each setting tried (σ0, η_μ, η_σ, η_B; auto = pagmo's):", "",
             "| σ0 | η_μ | η_σ | η_B | median MSE |", "|---|---|---|---|---|"]
    for r in rows:
        x = r["xnes"]
        lines.append(f"| {auto(x['sigma0'])} | {auto(x['eta_mu'])} | {auto(x['eta_sigma'])} | {auto(x['eta_b'])} | {fmt(r['median'])} |")
    lines += ["", "Seeds 201–215, median MSE: xNES with pagmo's values and with the defaults, beside the others (their defaults):", "",
              "| setting | xNES, pagmo's values | xNES, defaults | pso | cmaes | sade |", "|---|---|---|---|---|---|"]
    for r in data["checked"]:
        lines.append(f"| {r['setting']} | {fmt(r['xnes pagmo'])} | **{fmt(r['xnes defaults'])}** | {fmt(r['pso'])} | "
                     f"{fmt(r['cmaes'])} | {fmt(r['sade'])} |")
    return "\n".join(lines)


def bench_rows(text):
    """The benchmark's lines (bench/optimizer_bench.cpp) as dicts."""
    rows = []
    for line in text.splitlines()[1:]:
        tokens = line.split()
        if len(tokens) < 9:
            continue
        row = {"setting": f"{tokens[0]} {tokens[1]}", "optimizer": tokens[2], "wall": tokens[3], "kernels": tokens[4],
               "pagmo": tokens[5], "recording": tokens[6], "rest": tokens[7]}
        rest = tokens[8:]
        values = []
        while rest:
            value = rest.pop(0)
            if rest and rest[0] == "%":
                value += " %"
                rest.pop(0)
            values.append(value)
        row["overhead"], row["floor"], row["evaluations"] = values
        rows.append(row)
    return rows


def bench_table(text):
    lines = ["| setting | optimiser | run [s] | kernels [s] | pagmo's generations [s] | recording passes [s] | rest [s] "
             "| outside the kernels | floor: pagmo's generations alone |",
             "|---|---|---|---|---|---|---|---|---|"]
    for r in bench_rows(text):
        lines.append(f"| {r['setting']} | {r['optimizer']} | {r['wall']} | {r['kernels']} | {r['pagmo']} | {r['recording']} "
                     f"| {r['rest']} | {r['overhead']} | {r['floor']} |")
    return "\n".join(lines)


def between(doc, begin, end):
    if begin not in doc or end not in doc:
        sys.exit(f"{DOC} has no {begin} … {end} markers")
    return doc[doc.index(begin) + len(begin):doc.index(end)].strip("\n")


def replace_between(doc, begin, end, text):
    between(doc, begin, end)
    return re.sub(re.escape(begin) + ".*?" + re.escape(end), lambda _: f"{begin}\n{text}\n{end}", doc, flags=re.S)


def load(directory):
    results = {}
    for key, _, _, _ in SETTINGS:
        path = pathlib.Path(directory) / f"optimizers-{key}.json"
        if path.exists():
            results[key] = json.loads(path.read_text())
    return results


def check(binary, threads):
    """The doc's tables are the stored data's; each setting's first seed runs again to the same finals."""
    doc = DOC.read_text()
    results = load(DATA)
    failures = []
    if len(results) != len(SETTINGS):
        failures.append(f"{DATA}: {len(results)} of {len(SETTINGS)} settings' summaries (optimizers-SETTING.json)")
    if between(doc, BEGIN, END) != f"{table(results)}\n\n{verdict(results)}":
        failures.append(f"{DOC}: the optimiser table is not what {DATA}/optimizers-*.json render (--load {DATA} --write)")
    if between(doc, BENCH_BEGIN, BENCH_END) != bench_table(BENCH_DATA.read_text()):
        failures.append(f"{DOC}: the overhead table is not what {BENCH_DATA} renders (--bench BINARY --write)")
    if between(doc, XNES_BEGIN, XNES_END) != xnes_table(json.loads(XNES_DATA.read_text())):
        failures.append(f"{DOC}: the xNES tables are not what {XNES_DATA} renders (--xnes --write)")
    for key, title, document, seeds in SETTINGS:
        if key not in results:
            continue
        first = (seeds or "1-15").split("-")[0].split(",")[0]
        names = ",".join(o["optimizer"] for o in results[key]["optimizers"])
        again = run(binary, first, names, threads, document)
        for stored, now in zip(results[key]["optimizers"], again["optimizers"]):
            final = now["final_mse"][0] if now["final_mse"] else None
            if final not in stored["final_mse"]:
                failures.append(f"{title}, {now['optimizer']}, seed {first}: final MSE {final} is not among the stored "
                                f"summary's {stored['final_mse']}")
    for f in failures:
        print(f"FAIL: {f}", file=sys.stderr)
    if failures:
        sys.exit(1)
    print(f"docs/tuning.md's optimiser tables are the stored runs'; {len(results)} settings' first seeds ran again the same")


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--cdnc", default="build/cli/cdnc")
    parser.add_argument("--seeds", default="1-15")
    parser.add_argument("--optimizers", default="pso,cmaes,xnes,sade")
    parser.add_argument("--threads", type=int, default=0)
    parser.add_argument("--only", help="settings to run (comma-separated keys); the others are loaded from --load")
    parser.add_argument("--save")
    parser.add_argument("--load")
    parser.add_argument("--bench", help="run this cdnc_optimizer_bench (--runs 5) and keep its output in docs/data")
    parser.add_argument("--check", action="store_true", help="tests/docs: the tables are the stored data's")
    parser.add_argument("--xnes", action="store_true", help="run xNES's settings (seeds 101-110, 201-215), keep them in docs/data")
    parser.add_argument("--write", action="store_true", help="replace the tables in docs/tuning.md")
    args = parser.parse_args()
    threads = ["--threads", str(args.threads)] if args.threads else []
    if args.check:
        check(args.cdnc, threads)
        return
    if args.bench:
        out = subprocess.run([args.bench, "--runs", "5"], capture_output=True, text=True, timeout=3600, check=True)
        BENCH_DATA.write_text(out.stdout)
        text = bench_table(out.stdout)
        if args.write:
            DOC.write_text(replace_between(DOC.read_text(), BENCH_BEGIN, BENCH_END, text))
        print(text)
        return
    if args.xnes:
        if args.load:  # the stored runs, rendered again
            data = json.loads(XNES_DATA.read_text())
        else:
            data = xnes_runs(args.cdnc, threads)
            XNES_DATA.write_text(json.dumps(data, indent=1) + "\n")
        text = xnes_table(data)
        if args.write:
            DOC.write_text(replace_between(DOC.read_text(), XNES_BEGIN, XNES_END, text))
        print(text)
        return
    only = set(args.only.split(",")) if args.only else None
    results = load(args.load) if args.load else {}
    for key, _, document, seeds in SETTINGS:
        if args.load and (only is None or key not in only):
            continue
        if only is not None and key not in only:
            continue
        results[key] = run(args.cdnc, seeds or args.seeds, args.optimizers, threads, document)
        if args.save:
            os.makedirs(args.save, exist_ok=True)
            (pathlib.Path(args.save) / f"optimizers-{key}.json").write_text(json.dumps(results[key]))
    text = f"{table(results)}\n\n{verdict(results)}"
    if args.write:
        DOC.write_text(replace_between(DOC.read_text(), BEGIN, END, text))
    print(text)


if __name__ == "__main__":
    main()
