"""Compare the controller kinds (cdnc, kanayama, ramsete, mpc) on one configuration.

    CDNC_URL=http://127.0.0.1:8080 python3 compare_kinds.py

POST /api/compare tunes one run per kind, each in its own PSO box (online, mpc runs its default
weights: it optimises online itself); the table is their scorecards.
"""
import os

from cdnc_client import Client

CONFIG = {"trajectory": {"kind": "circle", "radius": 1.0, "period": 30.0, "duration": 60.0}}


def main():
    client = Client(os.environ.get("CDNC_URL", "http://127.0.0.1:8080"))
    comparison = client.compare(CONFIG)
    print(f"compare group {comparison.group}: runs {', '.join(comparison.runs)}")
    print(f"{'kind':<9}  {'MSE':>10}  {'RMS pos [m]':>11}  {'max pos [m]':>11}  {'effort':>9}  weights")
    for run_id in comparison.runs:
        run = client.wait(run_id, timeout=600)
        if run.status != "done":
            print(f"{run.kind:<9}  {run.status}: {run.error or ''}")
            continue
        result = client.result(run_id)
        m = result.metrics

        def num(value, spec):
            return "-" if value is None else format(value, spec)
        weights = ", ".join(f"{w:.3g}" for w in result.weights[:5])
        more = ", …" if len(result.weights) > 5 else ""
        print(f"{run.kind:<9}  {num(m.mse, '.5f'):>10}  {num(m.rms_position, '.4f'):>11}  "
              f"{num(m.max_position, '.4f'):>11}  {num(m.effort, '.3g'):>9}  [{weights}{more}]")


if __name__ == "__main__":
    main()
