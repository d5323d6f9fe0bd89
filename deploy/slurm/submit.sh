#!/bin/bash
# Submits a study as a Slurm job array of N shards and a merge job that waits for all of them.
#   deploy/slurm/submit.sh STUDY.json OUTDIR N [extra sbatch options…]
# Prints the merge job's id. With --wait among the options, returns when the merge is done.
set -euo pipefail
if [ $# -lt 3 ]; then
  echo "usage: $0 STUDY.json OUTDIR N [sbatch options...]" >&2
  exit 2
fi
here=$(cd "$(dirname "$0")" && pwd)
study=$(realpath "$1"); out=$(realpath -m "$2"); shards=$3; shift 3
case "$shards" in ''|*[!0-9]*) echo "N must be a positive integer, got $shards" >&2; exit 2 ;; esac
[ "$shards" -ge 1 ] || { echo "N must be at least 1" >&2; exit 2; }
mkdir -p "$out"
wait_option=()
options=()
for option in "$@"; do
  if [ "$option" = "--wait" ]; then wait_option=(--wait); else options+=("$option"); fi
done
array=$(sbatch --parsable --array="0-$((shards - 1))" --chdir="$out" \
          --export="ALL,STUDY=$study,OUT=$out" "${options[@]}" "$here/study.sbatch")
array=${array%%;*}
sbatch --parsable "${wait_option[@]}" --dependency="afterok:$array" --kill-on-invalid-dep=yes \
  --chdir="$out" --export="ALL,OUT=$out,SHARDS=$shards" "${options[@]}" "$here/merge.sbatch"
