"""Checks deploy/kubernetes/study-job.yaml as parsed YAML: an Indexed Job on the project's image
whose pods take JOB_COMPLETION_INDEX as the shard of SHARDS = completions, read the study from a
ConfigMap and write their own file to a volume. The study in the ConfigMap must be a valid study
for the cdnc binary given as the second argument (if given)."""
import json
import subprocess
import sys

import yaml

failures = 0


def check(name, ok, detail=""):
    global failures
    print(("PASS " if ok else "FAIL ") + name + ("" if ok else ": " + str(detail)))
    failures += 0 if ok else 1


with open(sys.argv[1]) as f:
    docs = [d for d in yaml.safe_load_all(f) if d]
by_kind = {d["kind"]: d for d in docs}
check("the manifest holds a ConfigMap, a PersistentVolumeClaim and a Job",
      set(by_kind) == {"ConfigMap", "PersistentVolumeClaim", "Job"}, sorted(by_kind))
job = by_kind.get("Job", {})
config_map = by_kind.get("ConfigMap", {})
claim = by_kind.get("PersistentVolumeClaim", {})
spec = job.get("spec", {})
check("the Job is batch/v1", job.get("apiVersion") == "batch/v1")
check("completionMode is Indexed", spec.get("completionMode") == "Indexed", spec.get("completionMode"))
completions, parallelism = spec.get("completions"), spec.get("parallelism")
check("completions N and parallelism P are positive integers, P <= N",
      isinstance(completions, int) and isinstance(parallelism, int) and 1 <= parallelism <= completions,
      (completions, parallelism))
pod = spec.get("template", {}).get("spec", {})
check("pods never restart in place (a failed shard is retried as a new pod)", pod.get("restartPolicy") == "Never")
containers = pod.get("containers", [])
check("one container", len(containers) == 1, len(containers))
container = containers[0] if containers else {}
check("the container runs the project's image", str(container.get("image", "")).split(":")[0].endswith("cdnc"),
      container.get("image"))
command = " ".join(container.get("command", []) + container.get("args", []))
check("the shard is JOB_COMPLETION_INDEX of SHARDS", '--shard "$JOB_COMPLETION_INDEX/$SHARDS"' in command, command)
check("it runs cdnc study", "cdnc study " in command, command)
env = {e["name"]: e.get("value") for e in container.get("env", [])}
check("SHARDS equals completions", env.get("SHARDS") == str(completions), (env.get("SHARDS"), completions))
mounts = {m["name"]: m["mountPath"] for m in container.get("volumeMounts", [])}
volumes = {v["name"]: v for v in pod.get("volumes", [])}
study_volume = next((n for n, v in volumes.items() if "configMap" in v), None)
check("a volume from the ConfigMap holds the study",
      study_volume is not None and volumes[study_volume]["configMap"]["name"] == config_map.get("metadata", {}).get("name"))
study_path = f"{mounts.get(study_volume, '?')}/study.json"
check("the study is read from the ConfigMap's mount", study_path in command, (study_path, command))
results_volume = next((n for n, v in volumes.items() if "persistentVolumeClaim" in v), None)
check("results go to the claimed volume",
      results_volume is not None
      and volumes[results_volume]["persistentVolumeClaim"]["claimName"] == claim.get("metadata", {}).get("name"))
results_path = mounts.get(results_volume, "?")
check("each shard writes its own file on the results volume",
      f'{results_path}/shard-$JOB_COMPLETION_INDEX.jsonl' in command, command)
check("the claim can be written by many pods", "ReadWriteMany" in claim.get("spec", {}).get("accessModes", []))
study_text = config_map.get("data", {}).get("study.json", "")
try:
    study = json.loads(study_text)
    check("the ConfigMap's study is JSON with trials and variations", "trials" in study and "variations" in study)
except ValueError as e:
    check("the ConfigMap's study is JSON", False, e)
if len(sys.argv) > 2:
    # Validate it with the real binary on one shard of a great many (so it runs nothing much).
    out = subprocess.run([sys.argv[2], "study", "--shard", "99999/100000", "-"], input=study_text,
                         capture_output=True, text=True, timeout=60)
    check("cdnc accepts the ConfigMap's study", out.returncode == 0, out.stderr)
sys.exit(1 if failures else 0)
