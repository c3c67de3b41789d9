#!/usr/bin/env bash
# Which shards of a sharded sweep are finished, and how to rerun the others.
#
#   scripts/slurm/check.sh OUT SHARDS
#   FIGURES='fixtures/figures/fig4-4.toml' scripts/slurm/check.sh OUT SHARDS
#
# FIGURES: the sweep files the array runs (default: every fixtures/figures/*.toml);
# FIGURES, QUICK and MISSIONS, when set, are repeated in the rerun command, and
# CPUS_PER_TASK=C becomes its --cpus-per-task=C (as submit.sh --cpus-per-task C).
#
# A shard is finished when it has written the header of every sweep it runs
# (OUT/shard-K/NAME.shard-K-of-SHARDS.json); a shard still running or killed
# has at most its finished points in OUT/shard-K/.points/.
set -euo pipefail

OUT=${1:?usage: check.sh OUT SHARDS}
SHARDS=${2:?usage: check.sh OUT SHARDS}

names=()
for f in ${FIGURES:-$(ls fixtures/figures/*.toml)}; do
    names+=("$(basename "$f" .toml)")
done
missing=()
for ((k = 0; k < SHARDS; k++)); do
    for name in "${names[@]}"; do
        if [[ ! -f "$OUT/shard-$k/$name.shard-$k-of-$SHARDS.json" ]]; then
            missing+=("$k")
            break
        fi
    done
done
done_count=$((SHARDS - ${#missing[@]}))
echo "$done_count of $SHARDS shards finished (${#names[@]} sweeps each)"
if (( ${#missing[@]} > 0 )); then
    list=$(IFS=,; echo "${missing[*]}")
    echo "unfinished shards: $list"
    echo "if they failed (sacct -j <array job> --format=JobID,State,Elapsed), rerun only them:"
    env=""
    [[ -n "${FIGURES:-}" ]] && env+="FIGURES='$FIGURES' "
    [[ -n "${QUICK:-}" ]] && env+="QUICK=$QUICK "
    [[ -n "${MISSIONS:-}" ]] && env+="MISSIONS=$MISSIONS "
    cpus=""
    [[ -n "${CPUS_PER_TASK:-}" ]] && cpus="--cpus-per-task=$CPUS_PER_TASK "
    echo "  ${env}SHARDS=$SHARDS OUT=$OUT sbatch --array=$list ${cpus}--export=ALL scripts/slurm/sweep.sbatch"
    echo "then merge: OUT=$OUT sbatch scripts/slurm/merge.sbatch"
    exit 1
fi
echo "complete: merge with  OUT=$OUT sbatch scripts/slurm/merge.sbatch  (or naps merge $OUT/shard-* --out $OUT/merged)"
