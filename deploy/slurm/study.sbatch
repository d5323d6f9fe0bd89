#!/bin/bash
# One shard of a cdnc robustness study per array task. Submit with submit.sh (which also queues
# the merge), or by hand:
#   sbatch --array=0-$((N-1)) --export=ALL,STUDY=study.json,OUT=results deploy/slurm/study.sbatch
# Task I of N runs the trials whose index is I mod N into $OUT/shard-I.jsonl; the lines of all
# the shards, sorted by trial, are byte for byte those of `cdnc study study.json`.
#
# Environment: STUDY (the study document), OUT (a directory every node can write),
# CDNC (the cdnc binary; default: cdnc on PATH), THREADS (per task; default: the task's CPUs).
#SBATCH --job-name=cdnc-study
#SBATCH --array=0-3
#SBATCH --ntasks=1
#SBATCH --cpus-per-task=1
#SBATCH --output=%x-%A_%a.log
set -euo pipefail

: "${STUDY:?set STUDY to the study document}"
: "${OUT:?set OUT to the output directory}"
CDNC=${CDNC:-cdnc}
THREADS=${THREADS:-${SLURM_CPUS_PER_TASK:-1}}
: "${SLURM_ARRAY_TASK_ID:?run this as a job array (sbatch --array=0-N)}"
: "${SLURM_ARRAY_TASK_COUNT:?run this as a job array (sbatch --array=0-N)}"

mkdir -p "$OUT"
part="$OUT/shard-$SLURM_ARRAY_TASK_ID.jsonl"
# Write under a temporary name, so a half-written shard is never merged.
"$CDNC" study --shard "$SLURM_ARRAY_TASK_ID/$SLURM_ARRAY_TASK_COUNT" --threads "$THREADS" "$STUDY" > "$part.tmp"
mv "$part.tmp" "$part"
