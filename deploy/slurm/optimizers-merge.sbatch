#!/bin/bash
# The summary of a sharded `cdnc optimizers` comparison: $OUT/runs.jsonl (every shard's lines)
# and $OUT/summary.json. Queued by submit-optimizers.sh with --dependency=afterok:<array job>.
#SBATCH --job-name=cdnc-optimizers-merge
#SBATCH --ntasks=1
#SBATCH --cpus-per-task=1
#SBATCH --output=%x-%j.log
set -euo pipefail

: "${OUT:?set OUT to the output directory}"
: "${SHARDS:?set SHARDS to the number of array tasks}"
CDNC=${CDNC:-cdnc}

for ((i = 0; i < SHARDS; i++)); do
  [ -f "$OUT/runs-$i.jsonl" ] || { echo "missing $OUT/runs-$i.jsonl" >&2; exit 1; }
done
for ((i = 0; i < SHARDS; i++)); do cat "$OUT/runs-$i.jsonl"; done > "$OUT/runs.jsonl.tmp"
mv "$OUT/runs.jsonl.tmp" "$OUT/runs.jsonl"
"$CDNC" optimizers-summary < "$OUT/runs.jsonl" > "$OUT/summary.json"
