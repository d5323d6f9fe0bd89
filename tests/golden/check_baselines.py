#!/usr/bin/env python3
"""Golden check: baseline controllers and the scorecard (spec/BASELINES.md).

usage: check_baselines.py PATH/TO/cdnc     compare the binary with the model
       check_baselines.py --screen         screen the cases with the model alone

For every simulate case, runs `cdnc simulate` on the request and
reference_model.run on the same configuration, then compares
  - every column of every row and the mse, as check_simulate.py does:
    |a - b| <= 1e-9 * max(1, |a|, |b|);
  - every figure of `metrics`, relative as BASELINES.md asks:
    |a - b| <= 1e-9 * max(|a|, |b|); a null must be null on both sides, and
    the object must have exactly the eight keys;
  - the outcome.
`cdnc tune` and `cdnc compare` documents are checked too: offline runs are
re-run by the model from the returned weights (at a tolerance widened only
when the model shows those weights to be ill-conditioned, see tolerance_for),
online runs have their scorecard recomputed from the reported samples, and
each compare entry must equal `cdnc tune` of its kind on the same document.
Before any case it checks the model against the reference figures at the end
of BASELINES.md (default gains, default configuration: mse 0.4010 kanayama,
0.3177 ramsete, to the four digits given).  Prints one PASS/FAIL line per
case and exits non-zero on any failure.

--screen perturbs initial_pose.x by +-1e-14 in the model and prints, per case,
how far that moves the columns and the metrics, and how close the run comes to
the thresholds the scorecard counts (torque limit, wheel-speed clamp tolerance,
settle boundary): a case is only fit for a 1e-9 check if rounding-level
differences stay far below 1e-9 and no sample sits within rounding of a
threshold.
"""

import json
import math
import os
import sys
import time

sys.dont_write_bytecode = True  # keep the source tree clean
sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import reference_model as rm  # noqa: E402
from check_simulate import rel_diff as col_diff, run_binary  # noqa: E402  (the same measure and runner)

TOL = 1e-9

W_GENTLE = [0.8, 0.1, 0.5, 0.6, 0.1, 0.4, 0.9, 0.1, 0.6,
            0.9, 0.5, 0.7, 0.9, -0.5, -0.7, 0.2, 0.2]
W_GENTLE_HALF = [0.5 * x for x in W_GENTLE[:15]] + W_GENTLE[15:]
W_SAT = [3.0, 1.0, 2.0, 3.0, 1.0, 2.0, 3.0, 1.0, 2.0,
         3.0, 2.5, 3.0, 3.0, -2.5, -3.0, 0.5, 0.5]


def torque_list(n, scale, seed):
    """Deterministic pseudo-random torque pairs in [-scale, scale]."""
    out, s = [], seed
    for _ in range(n):
        pair = []
        for _ in range(2):
            s = (1103515245 * s + 12345) % (1 << 31)
            pair.append(round(scale * (2.0 * s / (1 << 31) - 1.0), 6))
        out.append(pair)
    return out


def kind(k, extra=None):
    """A configuration fragment selecting controller kind k."""
    cfg = {"controller": {"kind": k}}
    for key, value in (extra or {}).items():
        if key == "controller":
            cfg["controller"].update(value)
        else:
            cfg[key] = value
    return cfg


def circle_theta0(radius, period, ts):
    """theta_r(0) of a circle path, so that an initial pose can sit on it
    (e_theta(0) == 0 exactly: exercises sinc(0) = 1 in ramsete)."""
    x0, y0 = radius, 0.0
    a = 2.0 * math.pi * ts / period
    return math.atan2(radius * math.sin(a) - y0, radius * math.cos(a) - x0)


# (name, configuration, weights or None, torques or None)
CASES = [
    # the reference figures of BASELINES.md, against the binary
    ("kanayama_default_gains_default_config", kind("kanayama"), None, None),
    ("ramsete_default_gains_default_config", kind("ramsete"), None, None),
    # explicit default gains must equal no gains
    ("kanayama_explicit_default_gains", kind("kanayama"), [1, 4, 2, 2.5, 2.5], None),
    ("kanayama_circle_heavy_robot",
     kind("kanayama", {"trajectory": {"kind": "circle", "radius": 1.7, "period": 45.0,
                                      "duration": 60.0},
                       "robot": {"mass": 14.0, "inertia": 0.55}}),
     [2.0, 8.0, 3.0, 1.5, 3.5], None),
    ("ramsete_figure8_Ts0.25_sub7",
     kind("ramsete", {"trajectory": {"kind": "figure_eight", "amplitude": 1.3,
                                     "period": 50.0, "duration": 50.0},
                      "sample_time": 0.25, "substeps": 7}),
     [4.0, 0.5, 3.0, 2.0], None),
    ("kanayama_figure8_Ts1.0_sub3_slow_disturbance",
     kind("kanayama", {"trajectory": {"kind": "figure_eight", "amplitude": 0.7,
                                      "period": 80.0, "duration": 80.0},
                       "sample_time": 1.0, "substeps": 3,
                       "disturbance": {"amplitude": 0.5, "frequency": 0.7}}),
     [0.5, 2.0, 1.0, 1.0, 1.0], None),
    ("ramsete_big_wheels_strong_disturbance",
     kind("ramsete", {"trajectory": {"duration": 60.0},
                      "robot": {"wheel_radius": 0.1, "track_width": 0.5, "mass": 8.0,
                                "inertia": 0.25},
                      "disturbance": {"amplitude": 0.3, "frequency": 5.0}}),
     None, None),
    ("kanayama_no_disturbance_offset_pose_wrap",
     kind("kanayama", {"trajectory": {"kind": "circle", "radius": 1.2, "period": 30.0,
                                      "duration": 45.0},
                       "disturbance": {"amplitude": 0.0},
                       "initial_pose": {"x": -0.5, "y": 1.0, "theta": 7.5}}),
     None, None),
    ("ramsete_on_path_sinc0_zero_disturbance",
     kind("ramsete", {"trajectory": {"kind": "circle", "radius": 1.0, "period": 60.0,
                                     "duration": 30.0},
                      "disturbance": {"amplitude": 0.0},
                      "initial_pose": {"x": 1.0, "y": 0.0,
                                       "theta": circle_theta0(1.0, 60.0, 0.4)}}),
     None, None),
    ("ramsete_off_path_sinc0_e_y_nonzero",
     # heading on theta_r(0) but 0.2 m outside the circle: e_theta(0) == 0, e_y(0) != 0
     kind("ramsete", {"trajectory": {"kind": "circle", "radius": 1.0, "period": 60.0,
                                     "duration": 20.0},
                      "initial_pose": {"x": 1.2, "y": 0.0,
                                       "theta": circle_theta0(1.0, 60.0, 0.4)}}),
     [2.0, 0.7, 2.5, 2.5], None),
    ("ramsete_initial_theta_7.5_wrap",
     # e_theta enters ramsete unperiodically (k e_theta, sinc): the wrap matters
     kind("ramsete", {"trajectory": {"kind": "circle", "radius": 1.2, "period": 30.0,
                                     "duration": 30.0},
                      "initial_pose": {"x": -0.5, "y": 1.0, "theta": 7.5}}),
     None, None),
    ("ramsete_box_upper_gains_paper",
     kind("ramsete", {"trajectory": {"duration": 60.0}}), [10.0, 1.0, 5.0, 5.0], None),
    ("ramsete_box_upper_gains_figure8",
     kind("ramsete", {"trajectory": {"kind": "figure_eight", "duration": 40.0}}),
     [10.0, 1.0, 5.0, 5.0], None),
    ("kanayama_duration_37.3_Ts0.3_sub5",
     kind("kanayama", {"trajectory": {"kind": "circle", "radius": 2.0, "period": 40.0,
                                      "duration": 37.3},
                       "sample_time": 0.3, "substeps": 5}),
     [2.0, 6.0, 3.0, 4.0, 1.5], None),
    ("ramsete_one_sample_settle0",
     kind("ramsete", {"trajectory": {"duration": 0.4}, "scorecard": {"settle_time": 0.0}}),
     None, None),
    # open-loop torques replace a baseline law just as they replace the CDNC
    ("kanayama_kind_openloop_torques",
     kind("kanayama", {"trajectory": {"duration": 20.0}, "scorecard": {"settle_time": 2.0}}),
     None, torque_list(30, 4.0, 99)),
    ("ramsete_zeta0_b0_feedforward_only",
     kind("ramsete", {"trajectory": {"kind": "circle", "duration": 30.0}}),
     [0.0, 0.0, 2.5, 2.5], None),
    # torque-saturating gains: the clamp bites, `saturated` > 0
    # (harder gains, e.g. [5, 10, 5, 2.5, 2.5] at 0.3-0.5 N m, are chaotic:
    # 1e-14 in the initial pose moves the run by 1e-5 .. 1e-1; see --screen)
    # (the kanayama box's upper corner [10, 20, 10, 5, 5] is chaotic on every
    # path at the default limit too: --screen sensitivity 0.5 .. 2)
    ("kanayama_torque_saturating_limit1",
     kind("kanayama", {"trajectory": {"kind": "circle", "duration": 30.0},
                       "controller": {"torque_limit": 1.0}}),
     [3.0, 10.0, 4.0, 5.0, 5.0], None),
    ("ramsete_torque_saturating_limit0.5",
     kind("ramsete", {"trajectory": {"kind": "circle", "radius": 1.5, "period": 30.0,
                                     "duration": 30.0},
                      "initial_pose": {"x": 0.0, "y": 0.0, "theta": 0.0},
                      "controller": {"torque_limit": 0.5}}),
     [10.0, 1.0, 5.0, 5.0], None),
    # wheel-speed clamp bound: `wheel_limited` > 0
    ("kanayama_wheel_clamp_maxw3",
     kind("kanayama", {"trajectory": {"kind": "circle", "radius": 0.8, "period": 8.0,
                                      "duration": 24.0},
                       "robot": {"max_wheel_speed": 3.0}}),
     None, None),
    ("ramsete_wheel_clamp_maxw4",
     kind("ramsete", {"trajectory": {"kind": "circle", "radius": 1.0, "period": 10.0,
                                     "duration": 30.0},
                      "robot": {"max_wheel_speed": 4.0}}),
     None, None),
    # settled set: empty, non-default, boundary cases
    ("kanayama_shorter_than_settle_null",
     kind("kanayama", {"trajectory": {"duration": 8.0}}), None, None),
    ("ramsete_last_sample_before_settle_null",
     # samples at 0 .. 9.6 s: the last one is 0.4 s short of the default 10 s
     kind("ramsete", {"trajectory": {"duration": 10.0}}), None, None),
    ("ramsete_settle_25s",
     kind("ramsete", {"trajectory": {"duration": 60.0}, "scorecard": {"settle_time": 25.0}}),
     None, None),
    ("kanayama_settle_0_all_settled",
     kind("kanayama", {"trajectory": {"kind": "circle", "duration": 20.0},
                       "scorecard": {"settle_time": 0.0}}),
     None, None),
    ("kanayama_settle_on_sample_Ts0.3_k31",
     # 31 * 0.3 = 9.299999999999999 < 9.3: the 1e-9 tolerance keeps k = 31
     kind("kanayama", {"trajectory": {"kind": "circle", "radius": 1.3, "duration": 12.0},
                       "sample_time": 0.3, "substeps": 6,
                       "scorecard": {"settle_time": 9.3}}),
     None, None),
    ("ramsete_settle_within_tolerance_included",
     # 12.0 >= 12.0000000005 - 1e-9: k = 30 is settled
     kind("ramsete", {"trajectory": {"duration": 16.0},
                      "scorecard": {"settle_time": 12.0000000005}}),
     None, None),
    ("ramsete_settle_beyond_tolerance_excluded",
     # 12.0 < 12.000000002 - 1e-9: k = 30 is not settled, k = 31 is
     kind("ramsete", {"trajectory": {"duration": 16.0},
                      "scorecard": {"settle_time": 12.000000002}}),
     None, None),
    ("kanayama_settle_equals_duration_null",
     # samples 0 .. 39 at Ts 0.4 end at 15.6 s: settle 16 leaves S empty
     kind("kanayama", {"trajectory": {"duration": 16.0},
                       "scorecard": {"settle_time": 16.0}}),
     None, None),
    # the CDNC kind's scorecard
    ("cdnc_gentle_metrics_40s",
     {"trajectory": {"kind": "circle", "radius": 1.7, "period": 45.0, "duration": 40.0}},
     W_GENTLE_HALF, None),
    ("cdnc_explicit_kind_wheel_clamp_maxw3",
     kind("cdnc", {"trajectory": {"kind": "circle", "radius": 0.8, "period": 20.0,
                                  "duration": 30.0},
                   "robot": {"max_wheel_speed": 3.0}}),
     W_GENTLE_HALF, None),
    ("cdnc_saturating_limit1.5_settle5",
     {"trajectory": {"kind": "circle", "duration": 24.0},
      "controller": {"torque_limit": 1.5}, "scorecard": {"settle_time": 5.0}},
     W_SAT, None),
    # open loop: pairs at the limit are not "more than" it; pairs beyond it are
    ("openloop_at_and_beyond_limit",
     {"trajectory": {"duration": 30.0}, "scorecard": {"settle_time": 1.0}},
     None, [[3.0, -3.0], [3.0000001, 0.0], [0.0, -3.5], [-3.0, 3.0], [10.0, 10.0],
            [0.5, -0.25], [2.999, 2.999], [-7.0, 1.0], [0.0, 0.0], [1.0, -1.0]]),
]


# `cdnc tune` run documents.  Offline, the best weights drive the reported run,
# so the model reproduces it from the returned weights.  Online, the weights
# change every sample; the scorecard is recomputed from the reported samples
# (saturated: an applied torque on the limit).
# (name, configuration)
TUNE_CASES = [
    ("tune_offline_kanayama",
     kind("kanayama", {"trajectory": {"duration": 16.0}, "scorecard": {"settle_time": 4.0},
                       "pso": {"particles": 6, "iterations": 4},
                       "tuning": {"mode": "offline"}})),
    ("tune_offline_ramsete_circle",
     kind("ramsete", {"trajectory": {"kind": "circle", "duration": 16.0},
                      "pso": {"particles": 6, "iterations": 4},
                      "tuning": {"mode": "offline"}})),
    ("tune_offline_cdnc",
     {"trajectory": {"duration": 12.0}, "scorecard": {"settle_time": 4.0},
      "pso": {"particles": 6, "iterations": 4}, "tuning": {"mode": "offline"}}),
    ("tune_online_kanayama",
     kind("kanayama", {"trajectory": {"duration": 12.0}, "scorecard": {"settle_time": 4.0},
                       "pso": {"particles": 4, "iterations": 2},
                       "tuning": {"mode": "online", "horizon": 4}})),
    ("tune_online_ramsete_limit0.05_saturating",
     kind("ramsete", {"trajectory": {"duration": 12.0},
                      "controller": {"torque_limit": 0.05},
                      "scorecard": {"settle_time": 4.0},
                      "pso": {"particles": 4, "iterations": 2},
                      "tuning": {"mode": "online", "horizon": 4}})),
]


# `cdnc compare` documents: the kinds in order cdnc, kanayama, ramsete, mpc, each
# tuned with its own kind's box; each entry must equal `cdnc tune` of that kind
# on the same document, and (offline) the model re-derives its mse and metrics
# from its weights.
COMPARE_CASES = [
    ("compare_offline_paper",
     {"trajectory": {"duration": 12.0}, "scorecard": {"settle_time": 4.0},
      "pso": {"particles": 4, "iterations": 3}, "tuning": {"mode": "offline"}}),
    ("compare_offline_circle_limit0.5",
     {"trajectory": {"kind": "circle", "duration": 16.0},
      "controller": {"torque_limit": 0.5},
      "pso": {"particles": 5, "iterations": 3, "seed": 7}, "tuning": {"mode": "offline"}}),
    ("compare_online_figure8",
     {"trajectory": {"kind": "figure_eight", "duration": 8.0},
      "scorecard": {"settle_time": 2.0},
      "pso": {"particles": 3, "iterations": 2}, "tuning": {"mode": "online", "horizon": 3}}),
]

KIND_ORDER = ["cdnc", "kanayama", "ramsete", "mpc"]
# controller.kind mpc (issue 20): the model has no MPC solver (check_mpc.py checks its plans);
# its compare entry must be `cdnc tune` of mpc (offline) or `cdnc simulate` of mpc with its
# default weights (online), and its scorecard is recomputed from that run's samples.
MPC_BOX = ([0, 0, 0, 0, 0], [1000, 1000, 1000, 100, 10000])
MPC_DEFAULTS = [40, 20, 0, 1, 0]


def metric_diff(a, b):
    """BASELINES.md: 1e-9 relative.  null == null; null vs number fails."""
    if a is None and b is None:
        return 0.0
    if a is None or b is None:
        return float("inf")
    if a == b:
        return 0.0
    if not (math.isfinite(a) and math.isfinite(b)):
        return float("inf")
    return abs(a - b) / max(abs(a), abs(b))


def request_of(config, weights, torques):
    request = json.loads(json.dumps(config))
    if weights is not None:
        request["weights"] = weights
    if torques is not None:
        request["torques"] = torques
    return request


def fmt(v):
    return "null" if v is None else repr(v)


def check_reference_figures():
    """BASELINES.md, last section: the model itself must reproduce these."""
    ok = True
    for k, want in (("kanayama", 0.4010), ("ramsete", 0.3177)):
        got = rm.run({"controller": {"kind": k}})["mse"]
        good = abs(got - want) <= 0.5e-4
        ok = ok and good
        print("%s reference_figure_%-22s model mse=%.6f spec %.4f" % (
            "PASS" if good else "FAIL", k, got, want))
    return ok


def compare(out, ref, columns=True, tol=TOL):
    """Compare a run document with the model's; (worst, where, mworst, mwhere,
    problems)."""
    cols = ref["samples"]
    worst, where = 0.0, "-"
    problems = []
    samples = out.get("samples", {})
    for c in rm.COLUMNS if columns else []:
        got = samples.get(c)
        if got is None:
            problems.append("missing column %s" % c)
            continue
        if len(got) != len(cols[c]):
            problems.append("column %s has %d rows, expected %d" % (c, len(got), len(cols[c])))
            continue
        for k, (a, b) in enumerate(zip(got, cols[c])):
            d = col_diff(a, b)
            if d > worst:
                worst, where = d, "%s[%d] (cdnc %r, ref %r)" % (c, k, a, b)
    d = col_diff(out.get("mse"), ref["mse"])
    if d > worst:
        worst, where = d, "mse (cdnc %r, ref %r)" % (out.get("mse"), ref["mse"])
    mworst, mwhere = 0.0, "-"
    metrics = out.get("metrics")
    if not isinstance(metrics, dict):
        problems.append("no metrics object")
    else:
        keys = sorted(metrics)
        if keys != sorted(rm.METRIC_KEYS):
            problems.append("metrics keys %s, expected %s" % (keys, sorted(rm.METRIC_KEYS)))
        for key in rm.METRIC_KEYS:
            if key not in metrics:
                continue
            d = metric_diff(metrics[key], ref["metrics"][key])
            if d > tol:
                problems.append("metrics.%s cdnc %s, ref %s" % (
                    key, fmt(metrics[key]), fmt(ref["metrics"][key])))
            if d > mworst:
                mworst, mwhere = d, "%s (cdnc %s, ref %s)" % (
                    key, fmt(metrics[key]), fmt(ref["metrics"][key]))
    if out.get("outcome") != ref["outcome"]:
        problems.append("outcome cdnc %r, ref %r" % (out.get("outcome"), ref["outcome"]))
    return worst, where, mworst, mwhere, problems


def report(name, rows, worst, where, mworst, mwhere, problems, tol=TOL, note=""):
    ok = not problems and worst <= tol and mworst <= tol
    print("%s %-44s rows=%4d max_diff=%.3e at %s; metrics max_rel=%.3e at %s%s%s" % (
        "PASS" if ok else "FAIL", name, rows, worst, where, mworst, mwhere,
        ("  [%s]" % note) if note else "",
        ("\n     " + "\n     ".join(problems)) if problems else ""))
    return ok


def check_case(exe, name, config, weights, torques):
    out = run_binary(exe, request_of(config, weights, torques))
    ref = rm.run(config, weights=weights, torques=torques)
    res = compare(out, ref)
    return report(name, len(ref["samples"]["t"]), *res), res[0], res[2]


def check_tune(exe, name, config):
    out = run_binary(exe, config, "tune")
    k = config.get("controller", {}).get("kind", "cdnc")
    cfg = rm.deep_merge(rm.DEFAULTS, config)
    weights = out.get("weights") or []
    problems = []
    if out.get("kind", "cdnc") != k:
        problems.append("kind %r, expected %r" % (out.get("kind"), k))
    if len(weights) != rm.PARAMETER_COUNT[k]:
        problems.append("%d weights, expected %d" % (len(weights), rm.PARAMETER_COUNT[k]))
    elif k in rm.BOXES:
        lo, hi = rm.BOXES[k]
        if not all(a <= w <= b for w, a, b in zip(weights, lo, hi)):
            problems.append("weights %r outside the %s box" % (weights, k))
    if problems:
        return report(name, 0, 0.0, "-", 0.0, "-", problems), 0.0, 0.0
    tol, note = TOL, ""
    if cfg["tuning"]["mode"] == "offline":
        ref = rm.run(config, weights=weights)
        tol, sens = tolerance_for(config, weights)
        if tol > TOL:
            note = "ill-conditioned weights: sensitivity %.1e, tolerance %.1e" % (sens, tol)
        res = compare(out, ref, tol=tol)
        if tol > TOL:   # keep the summary's worst figures for the 1e-9 checks
            ok = report(name, len(ref["samples"]["t"]), *res, tol=tol, note=note)
            return ok, 0.0, 0.0
    else:
        samples = out.get("samples", {})
        ref = {"samples": samples, "outcome": out.get("outcome"),
               "mse": (sum(samples["cost"]) / len(samples["cost"])
                       if samples.get("cost") else float("nan")),
               "metrics": rm.scorecard(cfg, samples)}
        res = compare(out, ref, columns=False)
    return (report(name, len(out.get("samples", {}).get("t", [])), *res, tol=tol, note=note),
            res[0], res[2])


def check_compare(exe, name, config):
    out = run_binary(exe, config, "compare")
    cfg = rm.deep_merge(rm.DEFAULTS, config)
    entries = out.get("controllers") or []
    kinds = [e.get("kind") for e in entries]
    problems, notes = [], []
    worst = mworst = 0.0          # over the entries checked to 1e-9
    where = mwhere = "-"
    if kinds != KIND_ORDER:
        problems.append("kinds %r, expected %r" % (kinds, KIND_ORDER))
        entries = []
    for e in entries:
        k, weights = e["kind"], e.get("weights") or []
        cfg_k = rm.deep_merge(config, {"controller": {"kind": k}})
        if k == "mpc":
            lo, hi = MPC_BOX
            online = cfg["tuning"]["mode"] == "online"
            if len(weights) != 5 or not all(a <= w <= b for w, a, b in zip(weights, lo, hi)):
                problems.append("mpc: weights %r not 5 inside its box" % (weights,))
                continue
            if online and weights != MPC_DEFAULTS:
                problems.append("mpc: online compare ran weights %r, not its defaults" % (weights,))
            same = run_binary(exe, cfg_k, "simulate" if online else "tune")
            for key in ("weights", "mse", "metrics"):
                if same.get(key) != e.get(key):
                    problems.append("mpc: compare %s %r differs from %s's %r" % (
                        key, e.get(key), "simulate" if online else "tune", same.get(key)))
            samples = same.get("samples", {})
            ref = {"samples": samples, "outcome": same.get("outcome"),
                   "mse": sum(samples["cost"]) / len(samples["cost"]),
                   "metrics": rm.scorecard(cfg, samples)}
            w, wh, mw, mwh, pr = compare(e, ref, columns=False)
            problems += ["mpc: %s" % p for p in pr]
            if mw > mworst:
                mworst, mwhere = mw, "mpc %s" % mwh
            continue
        lo, hi = rm.BOXES[k]
        if len(weights) != rm.PARAMETER_COUNT[k]:
            problems.append("%s: %d weights, expected %d" % (k, len(weights),
                                                             rm.PARAMETER_COUNT[k]))
            continue
        if not all(a <= w <= b for w, a, b in zip(weights, lo, hi)):
            problems.append("%s: weights %r outside its box" % (k, weights))
        tuned = run_binary(exe, cfg_k, "tune")
        for key in ("weights", "mse", "metrics"):
            if tuned.get(key) != e.get(key):
                problems.append("%s: compare %s %r differs from tune's %r" % (
                    k, key, e.get(key), tuned.get(key)))
        tol = TOL
        if cfg["tuning"]["mode"] == "offline":
            ref = rm.run(cfg_k, weights=weights)
            tol, sens = tolerance_for(cfg_k, weights)
        else:
            # a compare entry has no samples: use the tune document's, which
            # must be the same run (checked above)
            samples = tuned.get("samples", {})
            ref = {"samples": samples, "outcome": tuned.get("outcome"),
                   "mse": sum(samples["cost"]) / len(samples["cost"]),
                   "metrics": rm.scorecard(cfg, samples)}
        if "outcome" not in e:
            e = dict(e, outcome=ref["outcome"])
        w, wh, mw, mwh, pr = compare(e, ref, columns=False, tol=tol)
        problems += ["%s: %s" % (k, p) for p in pr]
        if tol > TOL:
            notes.append("%s ill-conditioned (sensitivity %.1e): %.3e within %.1e"
                         % (k, sens, max(w, mw), tol))
            if w > tol:
                problems.append("%s: mse differs by %.3e" % (k, w))
            continue
        if w > worst:
            worst, where = w, "%s %s" % (k, wh)
        if mw > mworst:
            mworst, mwhere = mw, "%s %s" % (k, mwh)
    return (report(name, len(kinds), worst, where, mworst, mwhere, problems,
                   note="; ".join(notes)), worst, mworst)


def sensitivity(config, weights, torques=None, base=None):
    """How far 1e-14 in initial_pose.x moves the model's run: (columns, metrics)."""
    cfg = rm.deep_merge(rm.DEFAULTS, config)
    if base is None:
        base = rm.run(config, weights=weights, torques=torques)
    worst = mworst = 0.0
    for eps in (1e-14, -1e-14):
        pert = rm.deep_merge(config, {"initial_pose": {
            "x": float(cfg["initial_pose"]["x"]) + eps}})
        other = rm.run(pert, weights=weights, torques=torques)
        for c in rm.COLUMNS:
            if len(other["samples"][c]) != len(base["samples"][c]):
                worst = float("inf")
                continue
            for a, b in zip(base["samples"][c], other["samples"][c]):
                worst = max(worst, col_diff(a, b))
        for key in rm.METRIC_KEYS:
            mworst = max(mworst, metric_diff(base["metrics"][key], other["metrics"][key]))
    return worst, mworst


def tolerance_for(config, weights):
    """The tolerance for a run whose weights come from the binary's own PSO.

    The fixed cases are screened to be well conditioned; tuned weights are not
    chosen by this script and may sit where rounding-level differences grow
    (e.g. a saturating CDNC).  Such a run is checked to 100x the spread the
    model itself shows under a 1e-14 perturbation, never tighter than 1e-9."""
    worst, mworst = sensitivity(config, weights)
    sens = max(worst, mworst)
    return max(TOL, 100.0 * sens), sens


def screen_case(name, config, weights, torques):
    """Rounding sensitivity and threshold margins of one case, model only."""
    base, requested = rm.run_with_requests(config, weights=weights, torques=torques)
    cfg = rm.deep_merge(rm.DEFAULTS, config)
    worst, mworst = sensitivity(config, weights, torques, base)
    # margins to the thresholds the scorecard counts
    cols = base["samples"]
    lim = float(cfg["controller"]["torque_limit"])
    wmax = float(cfg["robot"]["max_wheel_speed"])
    ts = float(cfg["sample_time"])
    settle = float(cfg["scorecard"]["settle_time"])
    tmargin = min([abs(abs(t) - lim) for pair in requested for t in pair]
                  or [float("inf")])
    # a wheel on the clamp sits within rounding of max_wheel_speed, inside the
    # tolerance band; any other wheel speed must stay well clear of the band
    wheels = [abs(w) for c in ("wheel_right", "wheel_left") for w in cols[c]]
    on_clamp = [w for w in wheels if abs(w - wmax) <= 1e-12]
    wclamp = max([abs(w - wmax) for w in on_clamp] or [0.0])
    wmargin = min([abs(w - (wmax - rm.WHEEL_TOL)) for w in wheels if abs(w - wmax) > 1e-12]
                  or [float("inf")])
    smargin = min([abs(k * ts - (settle - rm.SETTLE_TOL)) for k in range(len(cols["t"]))]
                  or [float("inf")])
    m = base["metrics"]
    print("%-44s n=%4d col_sens=%.1e metric_sens=%.1e  |tau|-lim>=%.1e "
          "on-clamp|wheel-max|<=%.0e other|wheel|-(max-1e-9)>=%.1e  t-settle>=%.1e  "
          "sat=%.4f wl=%.4f rms_p=%s" % (
              name, len(cols["t"]), worst, mworst, tmargin, wclamp, wmargin, smargin,
              m["saturated"], m["wheel_limited"], fmt(m["rms_position"])))


def main():
    if len(sys.argv) != 2:
        print(__doc__)
        return 2
    if sys.argv[1] == "--screen":
        for case in CASES:
            screen_case(*case)
        return 0
    exe = sys.argv[1]
    start = time.time()
    failures = 0 if check_reference_figures() else 1
    worst = mworst = 0.0
    checks = ([(name, lambda n=name, c=config, w=weights, t=torques: check_case(exe, n, c, w, t))
               for name, config, weights, torques in CASES]
              + [(name, lambda n=name, c=config: check_tune(exe, n, c)) for name, config in TUNE_CASES]
              + [(name, lambda n=name, c=config: check_compare(exe, n, c)) for name, config in COMPARE_CASES])
    for name, check in checks:
        try:
            ok, w, mw = check()
            worst, mworst = max(worst, w), max(mworst, mw)
            if not ok:
                failures += 1
        except Exception as exc:  # noqa: BLE001
            print("FAIL %-44s error: %s" % (name, exc))
            failures += 1
    total = len(CASES) + len(TUNE_CASES) + len(COMPARE_CASES) + 1
    print("%d/%d cases passed in %.1f s; worst column diff %.3e, worst metric rel diff %.3e"
          % (total - failures, total, time.time() - start, worst, mworst))
    return 1 if failures else 0


if __name__ == "__main__":
    sys.exit(main())
