#!/usr/bin/env bash
# The sweeps behind docs/RESULTS.md "active planning": the four plans at the baseline
# (n = 2000), then the active planner against the initial σ and against visibility (n = 1000).
# Resumable: every sweep keeps its finished points (DIR/.points) and this script skips a sweep
# whose summary exists, so after an interruption rerun it to continue.
# Usage: scripts/run-active.sh [NAPS_BINARY]   (default: target/release/naps)
set -u
cd "$(dirname "$0")/.."
N=${1:-target/release/naps}
for stem in baseline active visibility; do
  out=docs/active/$stem
  if [ -f $out/$stem.csv ]; then echo "done $stem"; continue; fi
  echo "== $stem $(date)"
  file=fixtures/active/$stem.toml
  [ $stem = active ] && file=fixtures/figures/active.toml   # also a figure of `cargo xtask reproduce`
  "$N" sweep $file --out $out --resume --flight-cache out/.flights-active || echo "FAILED $stem rc=$?"
done
echo "ALL DONE $(date)"
