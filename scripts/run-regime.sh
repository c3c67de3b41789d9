#!/usr/bin/env bash
# The sweeps behind docs/REGIME.md: the compute-matched front, then the two regime maps, one
# sweep per row. Resumable: every sweep keeps its finished points (DIR/.points) and this script
# skips a sweep whose summary exists, so after an interruption rerun it to continue; the flight
# cache (out/.flights-regime) flies a configuration shared by two sweeps once.
# Usage: scripts/run-regime.sh [NAPS_BINARY]   (default: target/release/naps)
set -u
cd "$(dirname "$0")/.."
N=${1:-target/release/naps}
for f in fixtures/sweeps/pareto-hypotheses.toml fixtures/regime/visibility-*.toml fixtures/regime/lambda-*.toml fixtures/regime/pareto-lambda3.toml; do
  stem=$(basename $f .toml)
  out=docs/regime/$stem
  [ $stem = pareto-hypotheses ] && out=docs/regime/pareto
  if [ -f $out/$stem.csv ]; then echo "done $stem"; continue; fi
  echo "== $stem $(date)"
  "$N" sweep $f --out $out --resume --flight-cache out/.flights-regime || echo "FAILED $stem rc=$?"
done
echo "ALL DONE $(date)"
