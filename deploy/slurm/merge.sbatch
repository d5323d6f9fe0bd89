#!/bin/bash
# Merges the shards of a study into $OUT/trials.jsonl (sorted by trial) and writes the summary
# $OUT/summary.json. Queued by submit.sh with --dependency=afterok:<array job>; by hand:
#   sbatch --dependency=afterok:$ARRAY_JOB --export=ALL,OUT=results,SHARDS=4 deploy/slurm/merge.sbatch
#SBATCH --job-name=cdnc-study-merge
#SBATCH --ntasks=1
#SBATCH --cpus-per-task=1
#SBATCH --output=%x-%j.log
set -euo pipefail

: "${OUT:?set OUT to the output directory}"
: "${SHARDS:?set SHARDS to the number of array tasks}"
CDNC=${CDNC:-cdnc}

for ((i = 0; i < SHARDS; i++)); do
  [ -f "$OUT/shard-$i.jsonl" ] || { echo "missing $OUT/shard-$i.jsonl" >&2; exit 1; }
done
# Every line starts {"trial":N, so the second ':'-field starts with the trial number.
for ((i = 0; i < SHARDS; i++)); do cat "$OUT/shard-$i.jsonl"; done \
  | LC_ALL=C sort -t: -k2,2n -s > "$OUT/trials.jsonl.tmp"
mv "$OUT/trials.jsonl.tmp" "$OUT/trials.jsonl"
"$CDNC" study-summary < "$OUT/trials.jsonl" > "$OUT/summary.json"
