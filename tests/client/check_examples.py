#!/usr/bin/env python3
"""The client's examples (clients/python/examples) run against a real server.

usage (through in_venv.py): check_examples.py CDNC_SERVER CDNC WEB_ROOT
The notebook runs with `jupyter nbconvert --execute` when Debian's python3-nbconvert and
python3-ipykernel are installed (scripts/install-deps.sh test installs them), else its code
cells run as one script. Prints PASS/FAIL lines; exits 1 on any failure.
"""
import json
import os
import re
import shutil
import subprocess
import sys
import tempfile

HERE = os.path.dirname(os.path.abspath(__file__))
EXAMPLES = os.path.join(HERE, "..", "..", "clients", "python", "examples")
sys.path.insert(0, os.path.join(HERE, "..", "api"))
from cdnc_server import Server  # noqa: E402

SERVER, CDNC, WEB = sys.argv[1:4]
failures = 0


def check(name, ok, detail=""):
    global failures
    print(("PASS " if ok else "FAIL ") + name + ("" if ok else ": " + str(detail)[-1500:]), flush=True)
    failures += 0 if ok else 1


def run(env, *args, timeout=300):
    return subprocess.run([sys.executable, *args], capture_output=True, text=True, env=env,
                          timeout=timeout, cwd=tempfile.gettempdir())


def has(module):
    return subprocess.run([sys.executable, "-c", f"import {module}"], capture_output=True).returncode == 0


def main():
    server = Server(SERVER, WEB)
    tmp = tempfile.mkdtemp(prefix="cdnc-examples-")
    env = dict(os.environ, CDNC_URL=f"http://127.0.0.1:{server.port}", MPLBACKEND="Agg")
    try:
        p = run(env, os.path.join(EXAMPLES, "seed_sweep.py"), "3")
        rows = re.findall(r"^\s+(\d)\s+\d+\s+done\s+(\d+\.\d+)\s+(\d+\.\d+)$", p.stdout, re.M)
        check("seed_sweep.py prints MSE and RMS position per seed",
              p.returncode == 0 and [r[0] for r in rows] == ["1", "2", "3"], p.stdout + p.stderr)

        p = run(env, os.path.join(EXAMPLES, "compare_kinds.py"))
        kinds = re.findall(r"^(cdnc|kanayama|ramsete)\s+\d+\.\d+\s+\d+\.\d+", p.stdout, re.M)
        check("compare_kinds.py prints a row per kind", p.returncode == 0 and
              sorted(kinds) == ["cdnc", "kanayama", "ramsete"], p.stdout + p.stderr)

        png = os.path.join(tmp, "run.png")
        p = run(dict(env, CDNC_PACE="200"), os.path.join(EXAMPLES, "live_plot.py"), "--save", png)
        done = re.search(r"run \d+ done: MSE", p.stdout)
        if has("matplotlib"):
            check("live_plot.py follows the events and saves the figure", p.returncode == 0 and done and
                  os.path.getsize(png) > 1000, p.stdout[-800:] + p.stderr)
        else:
            check("live_plot.py without matplotlib prints the samples", p.returncode == 0 and done and
                  "e_x =" in p.stdout, p.stdout[-800:] + p.stderr)

        notebook = os.path.join(EXAMPLES, "first_sweep.ipynb")
        # CDNC_CLIENT_NOTEBOOK_AS_SCRIPT=1 tries the path of a machine without nbconvert
        if has("nbconvert") and has("ipykernel") and not os.environ.get("CDNC_CLIENT_NOTEBOOK_AS_SCRIPT"):
            out = os.path.join(tmp, "executed.ipynb")
            # Debian's "python3" kernel is /usr/bin/python3, which has no cdnc_client: a kernel of
            # the venv's own, as docs/python.md tells a student to make.
            venv = os.environ["CDNC_CLIENT_VENV"]
            subprocess.run([sys.executable, "-m", "ipykernel", "install", "--prefix", venv, "--name",
                            "cdnc-client-venv"], check=True, capture_output=True)
            p = run(dict(env, JUPYTER_PATH=os.path.join(venv, "share", "jupyter")), "-m", "nbconvert",
                    "--to", "notebook", "--execute", "--output", out,
                    "--ExecutePreprocessor.kernel_name=cdnc-client-venv",
                    "--ExecutePreprocessor.timeout=300", notebook, timeout=600)
            ok = p.returncode == 0 and os.path.exists(out)
            text = ""
            if ok:
                cells = json.load(open(out, encoding="utf-8"))["cells"]
                text = "".join("".join(o.get("text", "")) for c in cells for o in c.get("outputs", []))
                ok = "field: pso.particles" in text and "study" in text and "RMS position p50" in text
            check("the notebook runs top to bottom (jupyter nbconvert --execute)", ok, p.stderr + text)
        else:
            cells = json.load(open(notebook, encoding="utf-8"))["cells"]
            script = os.path.join(tmp, "notebook.py")
            with open(script, "w", encoding="utf-8") as f:
                f.write("\n\n".join("".join(c["source"]) for c in cells if c["cell_type"] == "code"))
            p = run(env, script)
            check("the notebook's cells run as a script (no nbconvert)",
                  p.returncode == 0 and "field: pso.particles" in p.stdout, p.stdout + p.stderr)
    finally:
        server.stop()
        shutil.rmtree(tmp, ignore_errors=True)
    print(f"{failures} failure(s)")
    sys.exit(1 if failures else 0)


if __name__ == "__main__":
    main()
