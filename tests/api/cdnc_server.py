"""Starts cdnc-server on a free loopback port for the API tests, and stops it."""
import json
import os
import re
import signal
import subprocess
import tempfile
import time
import urllib.error
import urllib.request


class Server:
    def __init__(self, binary, web_root, *args, env=None):
        self.log = tempfile.NamedTemporaryFile(prefix="cdnc-api-", suffix=".log", delete=False)
        self.process = subprocess.Popen(
            [binary, "--host", "127.0.0.1", "--port", "0", "--data-dir", "", "--web-root", web_root,
             "--log-level", "debug", *args],
            stdout=self.log, stderr=subprocess.STDOUT, stdin=subprocess.DEVNULL, env=env)
        deadline = time.time() + 10
        self.port = None
        while time.time() < deadline and self.port is None:
            match = re.search(r"listening on https?://[^\s:]+:(\d+)", self.text())
            if match:
                self.port = int(match.group(1))
            elif self.process.poll() is not None:
                break
            else:
                time.sleep(0.02)
        if self.port is None:
            self.stop()
            raise RuntimeError("cdnc-server did not start:\n" + self.text())

    def text(self):
        with open(self.log.name, encoding="utf-8", errors="replace") as f:
            return f.read()

    def routes(self):
        """(METHOD, pattern) of every route the server registered (its debug log says)."""
        return set(re.findall(r"\] route (GET|POST|DELETE|PUT|PATCH) (\S+)", self.text()))

    def request(self, method, path, body=None, headers=None, raw=None):
        """(status, headers, body bytes) of one request."""
        data = raw if raw is not None else (json.dumps(body).encode() if body is not None else None)
        req = urllib.request.Request(f"http://127.0.0.1:{self.port}{path}", data=data, method=method,
                                     headers=headers or {})
        if data is not None and "Content-Type" not in (headers or {}):
            req.add_header("Content-Type", "application/json")
        try:
            with urllib.request.urlopen(req, timeout=30) as res:
                return res.status, res.headers, res.read()
        except urllib.error.HTTPError as e:
            return e.code, e.headers, e.read()

    def wait_for(self, run_id, statuses, timeout=30):
        deadline = time.time() + timeout
        while time.time() < deadline:
            _, _, body = self.request("GET", f"/api/runs/{run_id}")
            status = json.loads(body)["status"]
            if status in statuses:
                return status
            time.sleep(0.02)
        raise AssertionError(f"run {run_id} did not reach {statuses}")

    def stop(self):
        if self.process.poll() is None:
            self.process.send_signal(signal.SIGTERM)
            try:
                self.process.wait(timeout=5)
            except subprocess.TimeoutExpired:
                self.process.kill()
                self.process.wait()
        os.unlink(self.log.name)
