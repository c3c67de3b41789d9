#!/bin/bash
# Merge the shards written by sweep.sbatch into the outputs of one run.
#
# Runs after the array (submit.sh submits it with --dependency=afterok:<array
# job>). `naps merge` checks that the shards of each sweep agree on the sweep
# file's hash, n and seed and that every mission of every point and series is
# present exactly once; it refuses otherwise and names what is missing.
#
# Environment:
#   OUT    output root of the shards (default out/cluster); writes $OUT/merged/
#   NAPS   the naps binary (default target/release/naps)
#
#SBATCH --job-name=naps-merge
#SBATCH --cpus-per-task=1
#SBATCH --mem=4G
#SBATCH --time=00:30:00
#SBATCH --output=slurm-%x-%j.out
set -euo pipefail

OUT=${OUT:-out/cluster}
NAPS=${NAPS:-target/release/naps}
"$NAPS" merge "$OUT"/shard-* --out "$OUT/merged"
