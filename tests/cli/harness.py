"""What the CLI checks share: run the cdnc binary (argv[1]) and count PASS/FAIL lines."""
import subprocess
import sys

CDNC = sys.argv[1]
failures = 0


def run(args, stdin="", timeout=300):
    return subprocess.run([CDNC, *args], input=stdin, capture_output=True, text=True, timeout=timeout)


def check(name, ok, detail=""):
    global failures
    print(("PASS " if ok else "FAIL ") + name + ("" if ok else ": " + str(detail)[:400]))
    failures += 0 if ok else 1


def finish():
    sys.exit(1 if failures else 0)
