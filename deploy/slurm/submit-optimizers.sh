#!/bin/bash
# Submits a `cdnc optimizers` comparison as a Slurm job array of N shards and a summary job that
# waits for all of them (as submit.sh does for a study).
#   deploy/slurm/submit-optimizers.sh CONFIG.json OUTDIR N [extra sbatch options…]
# SEEDS and OPTIMIZERS in the environment pass on to the shards. Prints the summary job's id;
# with --wait among the options, returns when the summary is written.
set -euo pipefail
if [ $# -lt 3 ]; then
  echo "usage: $0 CONFIG.json OUTDIR N [sbatch options...]" >&2
  exit 2
fi
here=$(cd "$(dirname "$0")" && pwd)
config=$(realpath "$1"); out=$(realpath -m "$2"); shards=$3; shift 3
case "$shards" in ''|*[!0-9]*) echo "N must be a positive integer, got $shards" >&2; exit 2 ;; esac
[ "$shards" -ge 1 ] || { echo "N must be at least 1" >&2; exit 2; }
mkdir -p "$out"
wait_option=()
options=()
for option in "$@"; do
  if [ "$option" = "--wait" ]; then wait_option=(--wait); else options+=("$option"); fi
done
array=$(sbatch --parsable --array="0-$((shards - 1))" --chdir="$out" \
          --export="ALL,CONFIG=$config,OUT=$out" "${options[@]}" "$here/optimizers.sbatch")
array=${array%%;*}
sbatch --parsable "${wait_option[@]}" --dependency="afterok:$array" --kill-on-invalid-dep=yes \
  --chdir="$out" --export="ALL,OUT=$out,SHARDS=$shards" "${options[@]}" "$here/optimizers-merge.sbatch"
