#!/usr/bin/env python3
"""Records a fixed set of the server's API answers about runs and studies, times masked.

Two builds answer the same requests byte for byte (ids, documents, events) when their
recordings are equal:

    scripts/api_answers.py OLD/cdnc-server > old.txt
    scripts/api_answers.py build/server/cdnc-server > new.txt
    diff old.txt new.txt
    scripts/api_answers.py OLD/cdnc-server build/server/cdnc-server > across.txt  # restart on
    diff old.txt across.txt                                # the new build: today's files read

The scenario: a run and a study to done (detail, events, result, CSV, lists), a group, 404s,
a 409, a 503 beyond --max-queued, then SIGKILL with a run running and a run and a study
queued, and a restart: recovery (interrupted), lists, and the next ids. Each server listens on
127.0.0.1 on a free port, with its own data directory, and is stopped before the script ends.
Masked: ISO 8601 times, the elapsed seconds of an MPC solve, the status in a 201 (whether a
worker took the job before the answer was written is a race), and the progress and event ids of
the one run killed while running (how far it got depends on the machine; of its status
events only the last two, those recovery wrote, are recorded).
"""

import http.client
import json
import os
import re
import signal
import subprocess
import sys
import tempfile
import time

OFFLINE_SMALL = {"trajectory": {"duration": 2.0}, "sample_time": 0.1, "substeps": 2,
                 "pso": {"particles": 4, "iterations": 3}, "tuning": {"mode": "offline"}}
LONG_BUSY = {"tuning": {"mode": "offline"}, "pso": {"particles": 100, "iterations": 3000}}
SMALL_STUDY = {"base": {"controller": {"kind": "kanayama"}, "trajectory": {"duration": 12.0}},
               "trials": 5, "seed": 4,
               "variations": [{"field": "robot.mass", "uniform": [7, 13]},
                              {"field": "initial_pose.theta", "choice": [-0.5, 0.5]}],
               "failure": {"rms_position": 0.02}}

TIME = re.compile(r'\d{4}-\d\d-\d\dT\d\d:\d\d:\d\d(\.\d+)?Z')
SOLVE = re.compile(r'"solve_seconds":[0-9.eE+-]+')


def mask(text):
    return SOLVE.sub('"solve_seconds":#', TIME.sub('<time>', text))


class Server:
    def __init__(self, binary, data_dir, args=()):
        self.log_path = os.path.join(data_dir, "server.log")
        self.log = open(self.log_path, "ab")
        start = self.log.tell()
        self.proc = subprocess.Popen(
            [binary, "--host", "127.0.0.1", "--port", "0", "--data-dir", data_dir,
             "--keep-alive", "0.2", "--max-runs", "1", "--max-queued", "3", *args],
            stdout=self.log, stderr=subprocess.STDOUT)
        # The port is in the log line that says where the server listens.
        deadline = time.time() + 20
        self.port = None
        while time.time() < deadline and self.port is None:
            with open(self.log_path, "rb") as f:
                f.seek(start)
                found = re.search(rb'listening on http://127\.0\.0\.1:(\d+)', f.read())
            if found:
                self.port = int(found.group(1))
            else:
                time.sleep(0.05)
        if self.port is None:
            self.proc.kill()
            raise SystemExit("the server printed no port")

    def request(self, method, path, body=None):
        conn = http.client.HTTPConnection("127.0.0.1", self.port, timeout=60)
        headers = {"Content-Type": "application/json"} if body is not None else {}
        conn.request(method, path, json.dumps(body) if body is not None else None, headers)
        res = conn.getresponse()
        data = res.read().decode()
        conn.close()
        return res.status, res.getheader("Content-Type"), data

    def stop(self, sig=signal.SIGTERM):
        self.proc.send_signal(sig)
        try:
            self.proc.wait(timeout=20)
        except subprocess.TimeoutExpired:
            self.proc.kill()
            self.proc.wait()
        self.log.close()


def main():
    binary = sys.argv[1]
    # A second binary restarts on the first one's data directory: the store's files are read
    # across builds (the same schema).
    restart_binary = sys.argv[2] if len(sys.argv) > 2 else binary
    out = []

    def record(server, method, path, body=None, masks=(), last_events=0):
        status, ctype, data = server.request(method, path, body)
        if last_events:
            # Only the last events: how many came before depends on the machine.
            data = "\n\n".join(data.split("\n\n")[-last_events - 1:])
        text = mask(data)
        if method == "POST" and status == 201:
            # Whether the worker took a job before the answer was written is a race.
            masks = (*masks, (r'"status":"(queued|running|done)"', '"status":#'))
        for pattern, repl in masks:
            text = re.sub(pattern, repl, text)
        out.append(f"### {method} {path} -> {status} {ctype}\n{text}\n")
        return status, data

    def wait_final(server, kind, ident):
        for _ in range(600):
            status, _, data = server.request("GET", f"/api/{kind}/{ident}")
            if status == 200 and json.loads(data)["status"] not in ("queued", "running"):
                return
            time.sleep(0.05)
        raise SystemExit(f"{kind} {ident} did not finish")

    with tempfile.TemporaryDirectory(prefix="cdnc-api-answers-") as data_dir:
        server = Server(binary, data_dir)
        try:
            record(server, "POST", "/api/runs", OFFLINE_SMALL)
            wait_final(server, "runs", 1)
            for path in ("/api/runs/1", "/api/runs/1/events", "/api/runs/1/result",
                         "/api/runs/1/result.csv", "/api/runs", "/api/runs?limit=1",
                         "/api/runs/1/events?only=status"):
                record(server, "GET", path)
            record(server, "DELETE", "/api/runs/1")  # 409: done
            record(server, "POST", "/api/studies", SMALL_STUDY)
            wait_final(server, "studies", 1)
            for path in ("/api/studies/1", "/api/studies/1/trials", "/api/studies/1/paths",
                         "/api/studies/1/events", "/api/studies"):
                record(server, "GET", path)
            record(server, "POST", "/api/studies", {**SMALL_STUDY, "run": "1", "base": None})
            record(server, "POST", "/api/studies", {"trials": 0})
            for path in ("/api/runs/999", "/api/runs/abc", "/api/runs/0", "/api/studies/999",
                         "/api/studies/x/trials", "/api/runs/999/events"):
                record(server, "GET", path)
            # The queue: one running, three queued, the fifth refused; then a kill.
            record(server, "POST", "/api/runs", LONG_BUSY)  # run 2
            for _ in range(200):
                if json.loads(server.request("GET", "/api/runs/2")[2])["status"] == "running":
                    break
                time.sleep(0.05)
            record(server, "POST", "/api/runs", OFFLINE_SMALL)  # run 3, queued
            record(server, "POST", "/api/studies", SMALL_STUDY)  # study 2, queued
            record(server, "POST", "/api/compare", OFFLINE_SMALL)  # 503: a group of one a kind
            record(server, "POST", "/api/runs", OFFLINE_SMALL)  # run 4, queued (3 of 3)
            record(server, "POST", "/api/runs", OFFLINE_SMALL)  # 503
            record(server, "POST", "/api/studies", SMALL_STUDY)  # 503
            record(server, "GET", "/api/runs/3")
            record(server, "GET", "/api/studies/2")
            time.sleep(0.3)  # the writer's batches are stored
        finally:
            server.stop(signal.SIGKILL)

        # Run 2 was killed while running: how far it got (its progress, how many events it
        # sent) depends on the machine.
        progress = [(r'"progress":0\.0[0-9][0-9.eE+-]*', '"progress":#'), (r'"progress":0\.[1-9][0-9.eE+-]*', '"progress":#')]
        events = [*progress, (r'id: \d+', 'id: #')]
        server = Server(restart_binary, data_dir)
        try:
            record(server, "GET", "/api/runs", masks=progress)
            record(server, "GET", "/api/runs/2", masks=progress)
            record(server, "GET", "/api/runs/2/events?only=status", masks=events, last_events=2)
            record(server, "GET", "/api/runs/3")
            record(server, "GET", "/api/runs/3/events")
            record(server, "GET", "/api/studies")
            record(server, "GET", "/api/studies/2")
            record(server, "GET", "/api/studies/2/events")
            record(server, "GET", "/api/runs/1/result")
            record(server, "GET", "/api/runs/4")
            record(server, "POST", "/api/runs", OFFLINE_SMALL)  # the ids go on
            record(server, "POST", "/api/studies", SMALL_STUDY)
            record(server, "DELETE", "/api/runs/3")  # 409: interrupted
        finally:
            server.stop()
    sys.stdout.write("".join(out))


if __name__ == "__main__":
    main()
