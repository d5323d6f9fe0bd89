#!/bin/bash
# One shard of a `cdnc optimizers` comparison per array task (the runs I, I+N, … of the
# optimiser-major order), into $OUT/runs-I.jsonl. Submit with submit-optimizers.sh (which also
# queues the summary), or by hand:
#   sbatch --array=0-$((N-1)) --export=ALL,CONFIG=config.json,OUT=results deploy/slurm/optimizers.sbatch
#
# Environment: CONFIG (the configuration), OUT (a directory every node can write), SEEDS
# (default 1-15), OPTIMIZERS (default pso,cmaes,xnes,sade), CDNC (default: cdnc on PATH),
# THREADS (per task; default: the task's CPUs).
#SBATCH --job-name=cdnc-optimizers
#SBATCH --array=0-3
#SBATCH --ntasks=1
#SBATCH --cpus-per-task=1
#SBATCH --output=%x-%A_%a.log
set -euo pipefail

: "${CONFIG:?set CONFIG to the configuration}"
: "${OUT:?set OUT to the output directory}"
CDNC=${CDNC:-cdnc}
SEEDS=${SEEDS:-1-15}
OPTIMIZERS=${OPTIMIZERS:-pso,cmaes,xnes,sade}
THREADS=${THREADS:-${SLURM_CPUS_PER_TASK:-1}}
: "${SLURM_ARRAY_TASK_ID:?run this as a job array (sbatch --array=0-N)}"
: "${SLURM_ARRAY_TASK_COUNT:?run this as a job array (sbatch --array=0-N)}"

mkdir -p "$OUT"
part="$OUT/runs-$SLURM_ARRAY_TASK_ID.jsonl"
# Write under a temporary name, so a half-written shard is never summarised.
"$CDNC" optimizers --shard "$SLURM_ARRAY_TASK_ID/$SLURM_ARRAY_TASK_COUNT" --threads "$THREADS" \
  --seeds "$SEEDS" --optimizers "$OPTIMIZERS" "$CONFIG" > "$part.tmp"
mv "$part.tmp" "$part"
