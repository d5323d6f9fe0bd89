#!/usr/bin/env python3
"""GET /api/health latency while N connections hold a POST head whose body never comes (issue 29).

Starts the given cdnc-server on a free loopback port with a token, opens N connections that each
send a POST head (Content-Length: 100000, one byte of body) to a static path, an API route or a
path no route takes, without a token, then times 50 health requests on fresh connections and
prints the median and worst. Every socket is closed and the server stopped at the end.

    bench/slow_bodies.py build/server/cdnc-server [--connections 1000] [--paths /index.html]
"""
import argparse
import os
import re
import resource
import socket
import statistics
import subprocess
import sys
import tempfile
import time


def health_ms(port):
    start = time.perf_counter()
    with socket.create_connection(("127.0.0.1", port), timeout=60) as s:
        s.sendall(b"GET /api/health HTTP/1.1\r\nHost: 127.0.0.1\r\nConnection: close\r\n\r\n")
        data = b""
        while True:
            chunk = s.recv(4096)
            if not chunk:
                break
            data += chunk
    if not data.startswith(b"HTTP/1.1 200"):
        raise RuntimeError(f"health answered {data[:40]!r}")
    return (time.perf_counter() - start) * 1000.0


def main():
    parser = argparse.ArgumentParser()
    parser.add_argument("server")
    parser.add_argument("--connections", type=int, default=1000)
    parser.add_argument("--paths", default="/index.html,/api/runs,/api/nothing",
                        help="comma-separated paths the heads go to, in turn")
    args = parser.parse_args()
    soft, hard = resource.getrlimit(resource.RLIMIT_NOFILE)
    resource.setrlimit(resource.RLIMIT_NOFILE, (hard, hard))
    with tempfile.TemporaryDirectory() as tmp:
        log = open(os.path.join(tmp, "server.log"), "w+")
        server = subprocess.Popen([args.server, "--port", "0", "--data-dir", "", "--token", "bench-token-0123456789"],
                                  stdout=log, stderr=subprocess.STDOUT)
        sockets = []
        try:
            port = None
            for _ in range(100):
                time.sleep(0.05)
                log.seek(0)
                found = re.search(r"listening on http://127\.0\.0\.1:(\d+)", log.read())
                if found:
                    port = int(found.group(1))
                    break
            if port is None:
                raise RuntimeError("the server did not start")
            paths = args.paths.split(",")
            for i in range(args.connections):
                s = socket.create_connection(("127.0.0.1", port), timeout=10)
                s.sendall(f"POST {paths[i % len(paths)]} HTTP/1.1\r\nHost: 127.0.0.1\r\nContent-Type: application/json\r\n"
                          "Content-Length: 100000\r\n\r\n{".encode())
                sockets.append(s)
            time.sleep(0.5)
            latencies = [health_ms(port) for _ in range(50)]
            print(f"{args.connections} slow bodies held: GET /api/health median {statistics.median(latencies):.1f} ms, "
                  f"worst {max(latencies):.1f} ms (50 requests)")
        finally:
            for s in sockets:
                s.close()
            server.terminate()
            server.wait(timeout=10)


if __name__ == "__main__":
    sys.exit(main())
