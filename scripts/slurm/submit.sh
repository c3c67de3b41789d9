#!/usr/bin/env bash
# Submit NAPS figure sweeps to Slurm: a job array of SHARDS tasks, then a
# merge job that runs when every task has succeeded.
#
#   scripts/slurm/submit.sh SHARDS [OUT] [FIGURE.toml ...]
#
#   scripts/slurm/submit.sh 100                                   # every figure, thesis n
#   scripts/slurm/submit.sh 20 out/fig4-4 fixtures/figures/fig4-4.toml
#
# Run it from the repository root on the login node, after
# `cargo build --release -p naps-cli` (the tasks run target/release/naps).
# Extra sbatch options (partition, account) go in SBATCH_* variables, e.g.
# SBATCH_PARTITION=short SBATCH_ACCOUNT=myproj scripts/slurm/submit.sh 100
set -euo pipefail

SHARDS=${1:?usage: submit.sh SHARDS [OUT] [FIGURE.toml ...]}
OUT=${2:-out/cluster}
shift $(( $# >= 2 ? 2 : 1 ))
FIGURES=${*:-$(ls fixtures/figures/*.toml)}
NAPS=${NAPS:-target/release/naps}

[[ -x "$NAPS" ]] || { echo "no $NAPS: run cargo build --release -p naps-cli first" >&2; exit 2; }
for f in $FIGURES; do
    "$NAPS" sweep "$f" --dry-run >/dev/null   # fail now on a bad sweep file, not in 100 tasks
done
mkdir -p "$OUT"
export SHARDS OUT NAPS FIGURES
array=$(sbatch --parsable --array="0-$((SHARDS - 1))" --export=ALL scripts/slurm/sweep.sbatch)
merge=$(sbatch --parsable --dependency="afterok:${array}" --export=ALL scripts/slurm/merge.sbatch)
echo "array job $array ($SHARDS shards) -> $OUT/shard-*/"
echo "merge job $merge (after every shard succeeds) -> $OUT/merged/"
echo "check progress: scripts/slurm/check.sh $OUT $SHARDS"
