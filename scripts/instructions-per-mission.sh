#!/usr/bin/env bash
# Instructions per mission of each scorer at each hypothesis cap H (docs/REGIME.md): callgrind's
# instruction count of `naps run --missions M --scorers S` on one thread, divided by M. A count,
# not a time: the same for the same binary and inputs whatever else the machine is doing
# (docs/PERFORMANCE.md). Includes the process's start (a few million instructions).
# Usage: scripts/instructions-per-mission.sh NAPS_BINARY MISSIONS OUT.csv
set -euo pipefail
bin=$1; m=$2; out=$3
cfg=$(mktemp --suffix=.toml); trap 'rm -f "$cfg" "$cfg.cg" "$cfg.log"' EXIT
echo "scorer,max_hypotheses,missions,instructions,instructions_per_mission" > "$out.tmp"
for h in 10 20 30 45 60 90; do
  for s in pos naps ums; do
    printf '[estimator]\nmax_hypotheses = %s\n' "$h" > "$cfg"
    RAYON_NUM_THREADS=1 valgrind --tool=callgrind --callgrind-out-file="$cfg.cg" --log-file="$cfg.log" \
      "$bin" run --missions "$m" --scorers "$s" --config "$cfg" > /dev/null 2>&1
    ir=$(sed -n 's/.*Collected : \([0-9]*\).*/\1/p' "$cfg.log" | tail -1)
    echo "$s,$h,$m,$ir,$((ir / m))" >> "$out.tmp"
  done
done
mv "$out.tmp" "$out"
