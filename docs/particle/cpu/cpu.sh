#!/bin/sh
# CPU seconds (user + sys) of 20 missions per estimator, one thread.
cd /work/wt-pf2
out=docs/particle/cpu/cpu.csv
[ -f $out ] || echo "proposal,particles,estimator,missions,cpu_seconds" > $out
for spec in "measurement 200 pos docs/particle/measurement.toml" "measurement 200 naps docs/particle/measurement.toml" \
            "measurement 200 pf docs/particle/measurement.toml" "measurement 200 pf_naps docs/particle/measurement.toml" \
            "motion 200 pf /dev/null" "motion 200 pf_naps /dev/null" \
            "measurement 1000 pf docs/particle/measurement-1000.toml" "measurement 1000 pf_naps /tmp/pf2-m1000.toml"; do
  set -- $spec
  grep -q "^$1,$2,$3," $out && continue
  t=$( { RAYON_NUM_THREADS=1 /usr/bin/time -f "%U %S" target/release/naps run -n 20 --scorers $3 --config $4 --json > /dev/null; } 2>&1 | tail -1)
  echo "$1,$2,$3,20,$(echo $t | awk '{print $1 + $2}')" >> $out
done
