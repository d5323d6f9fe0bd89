"""The docs say only what exists: links, anchors and images resolve; flags and fields are real.

usage: check_docs.py REPO_ROOT CDNC CDNC_SERVER CDNC_BENCH|- WEB_ROOT

- Every relative link in README.md and docs/*.md names a file of the repository, and its
  `#anchor` a heading of that file (GitHub's slugs); every image exists and is under 300 KB.
- Every `--flag` in a code span or block that runs `cdnc`, `cdnc-server`, `scripts/run.sh`,
  `cdnc_bench` or `cdnc_streams_bench` is one that the program's `--help` lists.
- Every configuration field named in a code span (`robot.mass`, `tuning.horizon`, ...) is a field
  of `GET /api/config` for some controller kind, or of `GET /api/config?trajectory=waypoints`.
"""
import json
import os
import re
import subprocess
import sys
import urllib.parse

sys.path.insert(0, os.path.join(os.path.dirname(__file__), "..", "api"))
from cdnc_server import Server  # noqa: E402

CONFIG_ROOTS = ("robot", "pso", "tuning", "trajectory", "controller", "disturbance", "initial_pose", "plant",
                "scorecard")
MAX_IMAGE_BYTES = 300 * 1024
# The options of Slurm's sbatch that the docs of studies name (deploy/slurm/submit.sh).
SBATCH_FLAGS = ("--array", "--dependency", "--wait", "--partition", "--cpus-per-task")
# A code line that starts with one of these runs another program: its flags are not ours.
EXTERNAL_TOOLS = ("curl", "docker", "podman", "sbatch", "kubectl", "npm", "node", "cmake", "ctest", "git",
                  "apt-get", "pip", "openssl", "hyperfine", "wrk", "srun", "squeue", "scancel",
                  "python3 -m venv", "python -m ipykernel", "stress-ng")


def slug(heading):
    """GitHub's anchor for a heading: lower case, punctuation dropped, spaces to hyphens."""
    text = re.sub(r"`|\*\*|\*", "", heading.strip().lower())
    text = re.sub(r"\[([^\]]*)\]\([^)]*\)", r"\1", text)
    text = re.sub(r"[^\w\- ]", "", text, flags=re.UNICODE)
    return text.replace(" ", "-")


def anchors(path):
    seen, result, fence = {}, set(), False
    with open(path, encoding="utf-8") as f:
        for line in f:
            if line.startswith("```"):
                fence = not fence
            elif not fence and re.match(r"^#{1,6} ", line):
                base = slug(line.lstrip("#"))
                n = seen.get(base, 0)
                seen[base] = n + 1
                result.add(base if n == 0 else f"{base}-{n}")
    return result


def code_texts(text):
    """The code blocks' lines and the inline code spans of a Markdown text."""
    blocks = re.findall(r"^```[^\n]*\n(.*?)^```", text, flags=re.S | re.M)
    prose = re.sub(r"^```[^\n]*\n.*?^```", "", text, flags=re.S | re.M)
    lines = [line for block in blocks for line in block.split("\n")]
    return lines + re.findall(r"`([^`\n]+)`", prose)


def help_flags(command):
    out = subprocess.run(command + ["--help"], capture_output=True, text=True, timeout=30)
    return set(re.findall(r"--[a-z][a-z0-9-]*", out.stdout + out.stderr))


def config_fields(server):
    """Dotted paths of every field of GET /api/config, for every controller kind."""
    fields = set()

    def walk(prefix, value):
        fields.add(prefix)
        if isinstance(value, dict):
            for key, child in value.items():
                walk(f"{prefix}.{key}", child)

    _, _, body = server.request("GET", "/api/controllers")
    kinds = [c["kind"] for c in json.loads(body)["controllers"]]
    # Each controller kind's, and the waypoint path's trajectory fields (?trajectory=waypoints).
    for query in [""] + [f"?kind={kind}" for kind in kinds] + ["?trajectory=waypoints"]:
        status, _, body = server.request("GET", "/api/config" + query)
        assert status == 200, body
        for key, value in json.loads(body).items():
            walk(key, value)
    return fields


def main():
    root, cdnc, server_binary, bench, web_root = sys.argv[1:6]
    pages = [os.path.join(root, "README.md")] + sorted(
        os.path.join(root, "docs", name) for name in os.listdir(os.path.join(root, "docs"))
        if name.endswith(".md"))
    flags = {
        "cdnc": help_flags([cdnc]),
        "server": help_flags([server_binary]),
        "bench": help_flags([bench]) if bench != "-" else None,
        # Built beside cdnc_bench (bench/streams.cpp).
        "streams_bench": help_flags([os.path.join(os.path.dirname(bench), "cdnc_streams_bench")])
        if bench != "-" else None,
    }
    # The project's scripts, each by the name a code span calls it.
    for script in ("scripts/tuning_table.py", "scripts/controller_table.py", "scripts/optimizer_table.py", "bench/api_bench.py",
                   "bench/port_compare.py"):
        flags[os.path.basename(script)] = help_flags([sys.executable, os.path.join(root, script)])
    flags["check_baselines.py"] = {"--screen"}
    # The waypoint bench (tests/golden/waypoint_reference.cpp) has one flag and no --help.
    flags["cdnc_waypoint_reference"] = {"--bench"}
    # submit.sh passes sbatch's options on, and takes --wait itself.
    flags["submit.sh"] = set(SBATCH_FLAGS)
    anyone = set().union(*(f for f in flags.values() if f)) | set(SBATCH_FLAGS)
    server = Server(server_binary, web_root)
    try:
        fields = config_fields(server)
    finally:
        server.stop()

    problems, checked = [], {"links": 0, "images": 0, "flags": 0, "fields": 0}
    for page in pages:
        text = open(page, encoding="utf-8").read()
        name = os.path.relpath(page, root)
        for image, target in re.findall(r"(!?)\[[^\]]*\]\(([^)\s]+)[^)]*\)", text):
            if re.match(r"^[a-z]+:", target) or target.startswith("//"):
                continue  # an absolute URL: not ours to check
            path, _, anchor = target.partition("#")
            path = urllib.parse.unquote(path)
            resolved = os.path.normpath(os.path.join(os.path.dirname(page), path)) if path else page
            if not os.path.exists(resolved):
                problems.append(f"{name}: link to a missing file: {target}")
                continue
            if image:
                checked["images"] += 1
                if os.path.getsize(resolved) > MAX_IMAGE_BYTES:
                    problems.append(f"{name}: image over 300 KB: {target}")
            else:
                checked["links"] += 1
            if anchor and resolved.endswith(".md") and anchor not in anchors(resolved):
                problems.append(f"{name}: no heading for #{anchor} in {os.path.relpath(resolved, root)}")

        for code in code_texts(text):
            owner = None
            if re.match(r"\s*(\$ )?(%s)\b" % "|".join(EXTERNAL_TOOLS), code) or "build/tests/" in code:
                pass  # another program's flags, or a test program's (doctest's, a golden driver's)
            elif re.search(r"\bcdnc_bench\b", code):
                owner = "bench"
            elif re.search(r"\bcdnc_streams_bench\b", code):
                owner = "streams_bench"
            elif re.search(r"\bcdnc-server\b|scripts/run\.sh", code):
                owner = "server"
            elif re.search(r"(^|[\s/])cdnc\s", code):
                owner = "cdnc"
            else:
                script = re.search(r"\b(\w+\.(?:py|sh))\b", code)
                owner = script.group(1) if script and script.group(1) in flags else "anyone"
            known = anyone if owner == "anyone" else flags.get(owner)
            if owner and known is not None:
                for flag in re.findall(r"(?<![\w-])--[a-z][a-z0-9-]*", code):
                    checked["flags"] += 1
                    if flag not in known:
                        problems.append(f"{name}: {flag} is not a flag of {owner} --help: {code.strip()}")
            for field in re.findall(r"(?<![\w./-])((?:%s)\.[a-z_][a-z0-9_]*(?:\.[a-z_][a-z0-9_]*)*)" % "|".join(CONFIG_ROOTS), code):
                checked["fields"] += 1
                if field not in fields:
                    problems.append(f"{name}: {field} is not a configuration field: {code.strip()}")

    print(f"{len(pages)} pages: {checked['links']} links, {checked['images']} images, "
          f"{checked['flags']} flags, {checked['fields']} fields checked")
    for problem in problems:
        print("FAIL", problem)
    sys.exit(1 if problems else 0)


if __name__ == "__main__":
    main()
