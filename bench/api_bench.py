#!/usr/bin/python3
"""Through the API against `cdnc tune`: the default run's wall time, median of N each.
   api_bench.py BUILD_DIR [--runs N]
Starts cdnc-server (memory store, or SQLite with --sqlite) on a free port; a run's time is from POST /api/runs to its
`done` event on the event stream, the CLI's the whole process; the two alternate. Also times two and four runs started together (each run's
time, and the whole batch), and checks that every result equals the CLI's output byte for byte.
CPU times (less disturbed by other load than wall times): the CLI process's user + system time,
the server's on-CPU time from the POST to the `done` event of a lone run (every thread, from
/proc/PID/task/*/schedstat) and the client thread's own."""
import argparse
import http.client
import os
import resource
import json
import re
import statistics
import subprocess
import sys
import tempfile
import threading
import time

p = argparse.ArgumentParser()
p.add_argument("build")
p.add_argument("--runs", type=int, default=5)
p.add_argument("--no-data-dir", action="store_true", help="for a server before --data-dir existed")
p.add_argument("--sqlite", action="store_true",
               help="keep the runs in SQLite (a temporary --data-dir, the server's default store)"
               " rather than in memory")
p.add_argument("--server-arg", action="append", default=[],
               help="passed on to cdnc-server (repeat it), e.g. --server-arg=--event-interval --server-arg=0")
p.add_argument("--threads", type=int, default=0,
               help="tuning threads for both (cdnc tune --threads, cdnc-server --tuning-threads);"
               " 1 leaves no spin-waiting, so CPU times measure the work alone")
p.add_argument("--rounds-only", action="store_true", help="lone runs only, no concurrent batches")
args = p.parse_args()
cli = f"{args.build}/cli/cdnc"
server_bin = f"{args.build}/server/cdnc-server"

cli_times, cli_cpu, cli_out = [], [], None


def children_cpu():
    usage = resource.getrusage(resource.RUSAGE_CHILDREN)
    return usage.ru_utime + usage.ru_stime


def cli_run():
    global cli_out
    c0 = children_cpu()
    t0 = time.perf_counter()
    threads = ["--threads", str(args.threads)] if args.threads else []
    cli_out = subprocess.run([cli, "tune", *threads, "-"], input=b"{}", capture_output=True, check=True).stdout
    cli_times.append(time.perf_counter() - t0)
    cli_cpu.append(children_cpu() - c0)


cli_run()  # warm the page cache; not counted
cli_times.clear()

log = tempfile.NamedTemporaryFile(prefix="cdnc-bench-", suffix=".log")
data_dir = tempfile.TemporaryDirectory(prefix="cdnc-bench-") if args.sqlite else None
store = [] if args.no_data_dir else ["--data-dir", data_dir.name if data_dir else ""]
server = subprocess.Popen([server_bin, "--port", "0", *store, "--log-level", "warn",
                           *(["--tuning-threads", str(args.threads)] if args.threads else []),
                           *args.server_arg],
                          stdout=log, stderr=subprocess.STDOUT)
# warn level hides the "listening" line: ask the OS for the port instead.
port = None
for _ in range(200):
    text = subprocess.run(["ss", "-ltnpH"], capture_output=True, text=True).stdout
    m = re.search(rf"127\.0\.0\.1:(\d+)\s.*pid={server.pid},", text)
    if m:
        port = int(m.group(1))
        break
    time.sleep(0.02)
assert port, "server did not start"


server_side = []  # created → finished as the server recorded them [s]
client_cpu = []  # the client thread's CPU time for a run [s]
post_times = []  # POST /api/runs → 201 (the run is stored then) [s]
done_cpu = []  # the server's CPU time when a run's `done` arrived [s]


def server_cpu():
    """The server's on-CPU time so far [s], summed over its threads (ns resolution)."""
    total = 0
    for tid in os.listdir(f"/proc/{server.pid}/task"):
        try:
            with open(f"/proc/{server.pid}/task/{tid}/schedstat") as f:
                total += int(f.read().split()[0])
        except (FileNotFoundError, ProcessLookupError):
            pass  # a thread that ended meanwhile
    return total * 1e-9


def stamp(text):
    from datetime import datetime
    return datetime.strptime(text, "%Y-%m-%dT%H:%M:%S.%fZ").timestamp()


def one_run(times, results):
    conn = http.client.HTTPConnection("127.0.0.1", port, timeout=60)
    c0 = time.thread_time()
    t0 = time.perf_counter()
    conn.request("POST", "/api/runs", body=b"{}", headers={"Content-Type": "application/json"})
    run_id = json.loads(conn.getresponse().read())["id"]
    post_times.append(time.perf_counter() - t0)
    conn.request("GET", f"/api/runs/{run_id}/events")
    res = conn.getresponse()
    buffer = b""
    while b"event: done" not in buffer:
        chunk = res.read1(65536)
        if not chunk:
            break
        buffer = buffer[-64:] + chunk
    times.append(time.perf_counter() - t0)
    done_cpu.append(server_cpu())  # before the GETs below: formatting the result is not the run
    client_cpu.append(time.thread_time() - c0)
    conn.close()
    conn = http.client.HTTPConnection("127.0.0.1", port, timeout=60)
    conn.request("GET", f"/api/runs/{run_id}/result")
    results.append(conn.getresponse().read())
    conn.request("GET", f"/api/runs/{run_id}")
    detail = json.loads(conn.getresponse().read())
    server_side.append(stamp(detail["finished"]) - stamp(detail["created"]))


def batch(n):
    times, results = [], []
    threads = [threading.Thread(target=one_run, args=(times, results)) for _ in range(n)]
    t0 = time.perf_counter()
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    return times, time.perf_counter() - t0, results


try:
    api_times, api_cpu, identical = [], [], True
    # CLI and API runs alternate, so that a change in the machine's load hits both alike.
    for _ in range(args.runs):
        cli_run()
        s0 = server_cpu()
        times, _, results = batch(1)
        api_cpu.append(done_cpu[-1] - s0)  # POST → done
        api_times += times
        identical &= all(r + b"\n" == cli_out for r in results)  # the CLI adds a newline
    print(f"cdnc tune (process):      median {statistics.median(cli_times):.3f} s of {args.runs}")
    print(f"POST /api/runs → done:    median {statistics.median(api_times):.3f} s of {args.runs}"
          f" ({100 * (statistics.median(api_times) / statistics.median(cli_times) - 1):+.1f} %)")
    print(f"  paired (API / CLI):     median ratio {statistics.median(a / c for a, c in zip(api_times, cli_times)):.3f}")
    print(f"  POST → 201:             median {1000 * statistics.median(post_times[:args.runs]):.1f} ms"
          f" (max {1000 * max(post_times[:args.runs]):.1f})")
    print(f"  created → finished:     median {statistics.median(server_side):.3f} s (the server's own timestamps)")
    ratios = [a / c for a, c in zip(api_cpu, cli_cpu)]
    print(f"CPU time: cdnc tune median {statistics.median(cli_cpu):.3f} s, server during a run"
          f" {statistics.median(api_cpu):.3f} s (paired ratio {statistics.median(ratios):.3f}),"
          f" client {statistics.median(client_cpu):.3f} s")
    print(f"load average {os.getloadavg()[0]:.2f}")
    # --max-runs defaults to the cores (2 here): of 4 runs, 2 wait in the queue.
    for n in () if args.rounds_only else (2, 4):
        per_run, wall, spread = [], [], []
        for _ in range(max(1, args.runs // 2)):
            times, total, results = batch(n)
            per_run += times
            wall.append(total)
            spread.append(max(times) / min(times))
            identical &= all(r + b"\n" == cli_out for r in results)
        print(f"{n} runs at once:            median run {statistics.median(per_run):.3f} s, "
              f"slowest/fastest in a batch {statistics.median(spread):.2f} (median), "
              f"batch {statistics.median(wall):.3f} s")
    print("results identical to cdnc tune:", "yes" if identical else "NO")
finally:
    server.terminate()
    server.wait()
sys.exit(0 if identical else 1)
