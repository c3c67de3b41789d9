#!/usr/bin/env bash
# CPU per mission of each scorer at each hypothesis cap H, on one thread (docs/REGIME.md):
# user CPU seconds of `naps run --missions M --scorers S` (RAYON_NUM_THREADS=1) divided by M,
# three repetitions interleaved over (scorer, H) so a load change hits every cell alike; the
# median is the figure's value. CPU time, not wall time: a loaded machine stretches wall time
# but user time far less (no hardware counters on these VMs; see docs/PERFORMANCE.md).
# Usage: scripts/time-cpu-per-mission.sh NAPS_BINARY MISSIONS OUT.csv [--estimator 'KEY = VALUE']
#        [--scorers 'pos naps ums'] [--caps '10 20 30 45 60 90']
# --estimator adds a line to the [estimator] table of every run (e.g. 'match_weight = 3.0').
set -euo pipefail
bin=$1; m=$2; out=$3; shift 3
extra=""; scorers="pos naps ums"; caps="10 20 30 45 60 90"
while [ $# -gt 0 ]; do
  case $1 in
    --estimator) extra="$2"; shift 2 ;;
    --scorers) scorers="$2"; shift 2 ;;
    --caps) caps="$2"; shift 2 ;;
    *) echo "unknown option $1" >&2; exit 2 ;;
  esac
done
cfg=$(mktemp --suffix=.toml); trap 'rm -f "$cfg" "$cfg.time"' EXIT
echo "scorer,max_hypotheses,repetition,missions,user_seconds,ms_per_mission" > "$out.tmp"
for rep in 1 2 3; do
  for h in $caps; do
    for s in $scorers; do
      printf '[estimator]\nmax_hypotheses = %s\n%s\n' "$h" "$extra" > "$cfg"
      RAYON_NUM_THREADS=1 /usr/bin/time -o "$cfg.time" -f "%U" "$bin" run --missions "$m" \
        --scorers "$s" --config "$cfg" > /dev/null 2>&1
      t=$(tail -1 "$cfg.time")
      echo "$s,$h,$rep,$m,$t,$(python3 -c "print(round(1000*$t/$m, 3))")" >> "$out.tmp"
    done
  done
done
mv "$out.tmp" "$out"
