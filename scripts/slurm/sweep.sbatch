#!/bin/bash
# One shard of NAPS figure sweeps, as one task of a Slurm job array.
#
# Task K of an array of SHARDS tasks flies, at every point of every sweep in
# FIGURES, the missions i with i % SHARDS == K, and writes them to
# $OUT/shard-K/. Submit with scripts/slurm/submit.sh, or by hand:
#
#   sbatch --array=0-99 --export=ALL,SHARDS=100,OUT=out/cluster scripts/slurm/sweep.sbatch
#
# SHARDS must be given: it is the N of every task's --shard K/N, whatever
# array indices are resubmitted later (--array=3,17 reruns two failed tasks).
# A requeued or resubmitted task resumes: points it finished are not flown again.
#
# Environment:
#   SHARDS   (required) the number of shards N
#   OUT      output root (default out/cluster); shard K writes $OUT/shard-K/
#   FIGURES  sweep files, space-separated (default: every fixtures/figures/*.toml)
#   NAPS     the naps binary (default target/release/naps; build it first:
#            cargo build --release -p naps-cli)
#   MISSIONS missions per point and series (default: each file's thesis n)
#   QUICK    1: each file's quick n (`naps sweep --quick`) instead of its thesis n
#
#SBATCH --job-name=naps-sweep
#SBATCH --cpus-per-task=4
#SBATCH --mem-per-cpu=500M
#SBATCH --time=04:00:00
#SBATCH --output=slurm-%x-%A_%a.out
#SBATCH --requeue
set -euo pipefail

: "${SHARDS:?set SHARDS to the number of shards (the size of the array), e.g. --export=ALL,SHARDS=100}"
K=${SLURM_ARRAY_TASK_ID:?this script is a job-array task: submit it with sbatch --array=0-$((SHARDS - 1))}
if (( K >= SHARDS )); then
    echo "array index $K is not a shard of $SHARDS (0..$((SHARDS - 1)))" >&2
    exit 2
fi
OUT=${OUT:-out/cluster}
NAPS=${NAPS:-target/release/naps}
FIGURES=${FIGURES:-$(ls fixtures/figures/*.toml)}
# Results do not depend on the thread count; use the cores Slurm gave us.
export RAYON_NUM_THREADS=${SLURM_CPUS_PER_TASK:-1}

missions=()
if [[ -n "${MISSIONS:-}" ]]; then
    missions=(--missions "$MISSIONS")
elif [[ "${QUICK:-}" == 1 ]]; then
    missions=(--quick)
fi
for figure in $FIGURES; do
    echo "$(date -u +%FT%TZ) shard $K/$SHARDS: $figure"
    "$NAPS" sweep "$figure" --shard "$K/$SHARDS" --out "$OUT/shard-$K" --resume "${missions[@]}"
done
echo "$(date -u +%FT%TZ) shard $K/$SHARDS done"
