#!/usr/bin/env bash
# Submit NAPS figure sweeps to Slurm: a job array of SHARDS tasks, then a
# merge job that runs when every task has succeeded.
#
#   scripts/slurm/submit.sh [--quick] [--cpus-per-task C] SHARDS [OUT] [FIGURE.toml ...]
#
#   scripts/slurm/submit.sh 100                                   # every figure, thesis n
#   scripts/slurm/submit.sh 20 out/fig4-4 fixtures/figures/fig4-4.toml
#   scripts/slurm/submit.sh --quick --cpus-per-task 1 3 out/q fixtures/figures/fig4-4.toml
#
#   --quick             each file's quick n (QUICK=1 for the tasks: naps sweep --quick)
#   --cpus-per-task C   CPUs of each array task instead of sweep.sbatch's 4 (a node
#                       with fewer CPUs would never run a 4-CPU task)
#
# Run it from the repository root on the login node, after
# `cargo build --release -p naps-cli` (the tasks run target/release/naps, or
# the binary named by NAPS). MISSIONS=N sets n for every file.
# Extra sbatch options (partition, account) go in SBATCH_* variables, e.g.
# SBATCH_PARTITION=short SBATCH_ACCOUNT=myproj scripts/slurm/submit.sh 100
set -euo pipefail

usage="usage: submit.sh [--quick] [--cpus-per-task C] SHARDS [OUT] [FIGURE.toml ...]"
cpus=()
CPUS_PER_TASK=""
while [[ $# -gt 0 && "$1" == -* ]]; do
    case "$1" in
        --quick) export QUICK=1; shift ;;
        --cpus-per-task) cpus=(--cpus-per-task="${2:?$usage}"); CPUS_PER_TASK=$2; shift 2 ;;
        -h|--help) sed -n '2,/^set -euo/p' "$0" | sed '$d; s/^# \{0,1\}//'; exit 0 ;;
        *) echo "$usage" >&2; exit 2 ;;
    esac
done
SHARDS=${1:?$usage}
OUT=${2:-out/cluster}
shift $(( $# >= 2 ? 2 : 1 ))
env=""   # what check.sh and a rerun need to know besides OUT and SHARDS
if [[ $# -gt 0 ]]; then env="FIGURES='$*' "; fi
if [[ "${QUICK:-}" == 1 ]]; then env+="QUICK=1 "; fi
if [[ -n "${MISSIONS:-}" ]]; then env+="MISSIONS=$MISSIONS "; fi
if [[ -n "${CPUS_PER_TASK:-}" ]]; then env+="CPUS_PER_TASK=$CPUS_PER_TASK "; fi
FIGURES=${*:-$(ls fixtures/figures/*.toml)}
NAPS=${NAPS:-target/release/naps}

[[ -x "$NAPS" ]] || { echo "no $NAPS: run cargo build --release -p naps-cli first" >&2; exit 2; }
n=()
if [[ -n "${MISSIONS:-}" ]]; then n=(--missions "$MISSIONS"); elif [[ "${QUICK:-}" == 1 ]]; then n=(--quick); fi
for f in $FIGURES; do
    "$NAPS" sweep "$f" --dry-run "${n[@]}" >/dev/null   # fail now on a bad sweep file, not in 100 tasks
done
mkdir -p "$OUT"
export SHARDS OUT NAPS FIGURES
array=$(sbatch --parsable --array="0-$((SHARDS - 1))" "${cpus[@]}" --export=ALL scripts/slurm/sweep.sbatch)
merge=$(sbatch --parsable --dependency="afterok:${array}" --export=ALL scripts/slurm/merge.sbatch)
echo "array job $array ($SHARDS shards) -> $OUT/shard-*/"
echo "merge job $merge (after every shard succeeds) -> $OUT/merged/"
echo "check progress: ${env}scripts/slurm/check.sh $OUT $SHARDS"
