#!/usr/bin/env python3
"""Installs the client into a fresh venv as its docs say, then runs a check with that venv.

usage: in_venv.py CLIENT_SOURCE CHECK.py ARGS...

The venv sees Debian's packages (--system-site-packages: pip and setuptools for an offline build,
pandas, matplotlib, nbconvert when installed). The source is copied first because pip builds
in the source tree (build/, *.egg-info) and the checkout must stay clean.
"""
import os
import shutil
import subprocess
import sys
import tempfile


def main():
    source, check, *args = sys.argv[1:]
    with tempfile.TemporaryDirectory(prefix="cdnc-client-") as tmp:
        venv = os.path.join(tmp, "venv")
        subprocess.run([sys.executable, "-m", "venv", "--without-pip", "--system-site-packages", venv], check=True)
        python = os.path.join(venv, "bin", "python")
        copy = os.path.join(tmp, "src")
        shutil.copytree(source, copy, ignore=shutil.ignore_patterns("build", "*.egg-info", "__pycache__"))
        # --no-index: nothing from PyPI (there is no network); --no-build-isolation: Debian's setuptools.
        subprocess.run([python, "-m", "pip", "install", "-q", "--no-index", "--no-build-isolation",
                        "--disable-pip-version-check", copy], check=True)
        shutil.rmtree(copy)  # the installed copy must be what the check imports
        env = dict(os.environ, PYTHONDONTWRITEBYTECODE="1", CDNC_CLIENT_VENV=venv)
        env.pop("CDNC_TOKEN", None)
        env.pop("PYTHONPATH", None)
        sys.exit(subprocess.run([python, check, *args], env=env).returncode)


if __name__ == "__main__":
    main()
