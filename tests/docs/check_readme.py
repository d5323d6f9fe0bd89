"""The README's examples run as written, against a real server (issue 23: figures measured again
and checked by a test where practical).

usage: check_readme.py REPO_ROOT CDNC_SERVER WEB_ROOT

- The Python block of the tour runs (with the client from clients/python/src) and ends.
- Each curl command of the README whose next line is a `# STATUS BODY` comment answers that
  status and exactly that body.
"""
import json
import os
import re
import shlex
import subprocess
import sys

sys.path.insert(0, os.path.join(os.path.dirname(__file__), "..", "api"))
from cdnc_server import Server  # noqa: E402


def main():
    root, binary, web_root = sys.argv[1:4]
    text = open(os.path.join(root, "README.md"), encoding="utf-8").read()
    failures = passed = 0
    server = Server(binary, web_root)
    base = f"http://127.0.0.1:{server.port}"
    try:
        blocks = re.findall(r"```python\n(.*?)```", text, re.S)
        assert blocks, "README.md has no Python block"
        for block in blocks:
            code = block.replace("http://127.0.0.1:8080", base)
            env = {**os.environ, "PYTHONPATH": os.path.join(root, "clients", "python", "src")}
            done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120, env=env)
            ok = done.returncode == 0
            failures += not ok
            passed += ok
            print("PASS" if ok else "FAIL", "the Python block", "" if ok else done.stderr[-2000:])

        shell = re.findall(r"```sh\n(.*?)```", text, re.S)
        lines = [line for block in shell for line in block.replace("\\\n", " ").split("\n")]
        for command, comment in zip(lines, lines[1:]):
            expected = re.match(r"# (\d{3}) (\{.*\})$", comment.strip())
            if not command.startswith("curl ") or not expected:
                continue
            args = shlex.split(command.replace("http://127.0.0.1:8080", base))
            done = subprocess.run(args + ["-s", "-w", "\n%{http_code}"], capture_output=True, text=True, timeout=60)
            body, _, status = done.stdout.rpartition("\n")
            ok = status == expected.group(1) and json.loads(body) == json.loads(expected.group(2))
            failures += not ok
            passed += ok
            print("PASS" if ok else "FAIL", command[:90], "" if ok else f"-> {status} {body}")
    finally:
        server.stop()
    print(f"{passed} passed, {failures} failed")
    sys.exit(1 if failures else 0)


if __name__ == "__main__":
    main()
