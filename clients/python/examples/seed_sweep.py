"""A seed sweep: tune the CDNC with five PSO seeds and print a table of MSE and RMS position.

    CDNC_URL=http://127.0.0.1:8080 python3 seed_sweep.py [SEEDS]

Every run is queued first, so the server tunes them side by side; then each is waited for.
"""
import os
import sys

from cdnc_client import Client

# The defaults (the paper's online tuning on its 120 s path) plus a seed: well under a second a
# run here. A partial configuration like this merges over GET /api/config.
CONFIG = {"pso": {"seed": 1}}


def main():
    seeds = range(1, 1 + (int(sys.argv[1]) if len(sys.argv) > 1 else 5))
    client = Client(os.environ.get("CDNC_URL", "http://127.0.0.1:8080"))
    ids = {seed: client.start_run({**CONFIG, "pso": {**CONFIG["pso"], "seed": seed}})
           for seed in seeds}
    print(f"{'seed':>4}  {'run':>5}  {'status':<9}  {'MSE':>10}  {'RMS pos [m]':>11}")
    for seed, run_id in ids.items():
        run = client.wait(run_id, timeout=600)
        if run.status != "done":
            print(f"{seed:>4}  {run_id:>5}  {run.status:<9}  {run.error or ''}")
            continue
        result = client.result(run_id)
        rms = result.metrics.rms_position
        print(f"{seed:>4}  {run_id:>5}  {run.status:<9}  {result.mse:>10.5f}  "
              f"{'-' if rms is None else format(rms, '.4f'):>11}")


if __name__ == "__main__":
    main()
