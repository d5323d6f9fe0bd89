"""--max-body-bytes against the real server: a body up to the limit is read, one byte more is a 413
that states the limit, and the flag refuses a limit below 1 KiB.

usage: check_limits.py CDNC_SERVER WEB_ROOT
"""
import json
import os
import subprocess
import sys

sys.path.insert(0, os.path.dirname(__file__))
from cdnc_server import Server  # noqa: E402


def main():
    binary, web_root = sys.argv[1:3]
    failures = passed = 0

    def check(ok, what):
        nonlocal failures, passed
        passed += ok
        failures += not ok
        print("PASS" if ok else "FAIL", what)

    server = Server(binary, web_root, "--max-body-bytes", "4096")
    try:
        doc = json.dumps({"controller": {"kind": "kanayama"}, "trajectory": {"duration": 2}})
        at_limit = doc + " " * (4096 - len(doc))
        status, _, body = server.request("POST", "/api/simulate", raw=at_limit.encode())
        check(status == 200, f"a body of exactly the limit is read: {status}")
        status, _, body = server.request("POST", "/api/simulate", raw=(at_limit + " ").encode())
        check(status == 413 and "4096" in json.loads(body)["error"], f"one byte more is a 413 naming 4096: {status} {body[:120]}")
        status, _, body = server.request("POST", "/api/simulate", raw=(at_limit + " ").encode(),
                                         headers={"Content-Type": "application/x-www-form-urlencoded"})
        check(status == 413, f"form-encoded, one byte more: {status}")
    finally:
        server.stop()
    refused = subprocess.run([binary, "--max-body-bytes", "100"], capture_output=True, text=True, timeout=10)
    check(refused.returncode == 2 and "--max-body-bytes" in refused.stderr, "a limit below 1 KiB is refused")
    print(f"{passed} passed, {failures} failed")
    sys.exit(1 if failures else 0)


if __name__ == "__main__":
    main()
