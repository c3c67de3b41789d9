#!/bin/sh
# CPU seconds (user + sys) of 20 missions per estimator, one thread, and (with callgrind
# installed) the instructions per mission of missions 0..9 — the count a loaded machine does
# not move. Run from anywhere; uses the release binary of this checkout (cargo build --release).
set -eu
cd "$(dirname "$0")/../../.."
naps=target/release/naps
out=docs/particle/cpu/cpu.csv
ins=docs/particle/cpu/instructions.csv
[ -f $out ] || echo "proposal,particles,estimator,missions,cpu_seconds" > $out
[ -f $ins ] || echo "proposal,particles,estimator,missions,instructions_per_mission" > $ins
for spec in "measurement 200 pos docs/particle/measurement.toml" "measurement 200 naps docs/particle/measurement.toml" \
            "measurement 200 pf docs/particle/measurement.toml" "measurement 200 pf_naps docs/particle/measurement.toml" \
            "motion 200 pf /dev/null" "motion 200 pf_naps /dev/null" \
            "measurement 50 pf docs/particle/measurement-50.toml" "measurement 50 pf_naps docs/particle/measurement-50.toml" \
            "measurement 100 pf docs/particle/measurement-100.toml" "measurement 100 pf_naps docs/particle/measurement-100.toml" \
            "measurement 500 pf docs/particle/measurement-500.toml" "measurement 500 pf_naps docs/particle/measurement-500.toml" \
            "measurement 1000 pf docs/particle/measurement-1000.toml" "measurement 1000 pf_naps docs/particle/measurement-1000.toml"; do
  set -- $spec
  if ! grep -q "^$1,$2,$3," $out; then
    t=$( { RAYON_NUM_THREADS=1 /usr/bin/time -f "%U %S" $naps run -n 20 --scorers $3 --config $4 --json > /dev/null; } 2>&1 | tail -1)
    echo "$1,$2,$3,20,$(echo $t | awk '{print $1 + $2}')" >> $out
  fi
  if command -v valgrind > /dev/null && ! grep -q "^$1,$2,$3," $ins; then
    ir=$(RAYON_NUM_THREADS=1 valgrind --tool=callgrind --callgrind-out-file=/dev/null $naps run -n 10 --scorers $3 --config $4 --json 2>&1 >/dev/null | sed -n 's/.*Collected : \([0-9]*\).*/\1/p' | tail -1)
    echo "$1,$2,$3,10,$((ir / 10))" >> $ins
  fi
done
