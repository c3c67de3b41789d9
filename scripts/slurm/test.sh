#!/usr/bin/env bash
# The scripts' own logic, without Slurm and without flying a mission:
# submit.sh's sbatch calls (a fake sbatch records them), check.sh's shard list
# and rerun line, same-bytes.sh's verdicts. Run from the repository root:
#
#   scripts/slurm/test.sh
#
# Prints one line per check and "N passed, M failed"; exit 1 if any failed.
set -euo pipefail

cd "$(dirname "$0")/../.."
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
passed=0 failed=0
ok() { echo "ok    $1"; passed=$((passed + 1)); }
bad() { echo "FAIL  $1"; failed=$((failed + 1)); }
expect_in() { if grep -qF -- "$2" <<<"$3"; then ok "$1"; else bad "$1: no '$2' in: $3"; fi; }

# A fake sbatch: records its arguments and the variables the jobs read.
mkdir -p "$tmp/bin"
cat > "$tmp/bin/sbatch" <<'FAKE'
#!/bin/bash
n=$(( $(cat "$FAKE_LOG.n" 2>/dev/null || echo 99) + 1 )); echo $n > "$FAKE_LOG.n"
echo "sbatch $* | SHARDS=${SHARDS:-} OUT=${OUT:-} QUICK=${QUICK:-} FIGURES=${FIGURES:-}" >> "$FAKE_LOG"
echo $n
FAKE
printf '#!/bin/bash\nexit 0\n' > "$tmp/bin/naps"   # the dry run only
chmod +x "$tmp/bin/sbatch" "$tmp/bin/naps"
export FAKE_LOG=$tmp/sbatch.log

# submit.sh
out=$(PATH=$tmp/bin:$PATH NAPS=$tmp/bin/naps scripts/slurm/submit.sh --quick --cpus-per-task 1 3 "$tmp/o" fixtures/figures/fig4-4.toml)
log=$(cat "$FAKE_LOG")
expect_in "submit: the array 0..N-1 with --cpus-per-task" "sbatch --parsable --array=0-2 --cpus-per-task=1 --export=ALL scripts/slurm/sweep.sbatch" "$log"
expect_in "submit: the tasks see SHARDS, OUT, QUICK, FIGURES" "SHARDS=3 OUT=$tmp/o QUICK=1 FIGURES=fixtures/figures/fig4-4.toml" "$log"
expect_in "submit: the merge waits for the array (afterok)" "sbatch --parsable --dependency=afterok:100 --export=ALL scripts/slurm/merge.sbatch" "$log"
expect_in "submit: prints the job ids" "array job 100 (3 shards)" "$out"
expect_in "submit: prints the check.sh line with what it needs" "FIGURES='fixtures/figures/fig4-4.toml' QUICK=1 CPUS_PER_TASK=1 scripts/slurm/check.sh $tmp/o 3" "$out"
: > "$FAKE_LOG"
PATH=$tmp/bin:$PATH NAPS=$tmp/bin/naps scripts/slurm/submit.sh 2 "$tmp/o2" >/dev/null
log=$(cat "$FAKE_LOG")
expect_in "submit: default 4 CPUs (no --cpus-per-task), thesis n" "sbatch --parsable --array=0-1 --export=ALL scripts/slurm/sweep.sbatch | SHARDS=2 OUT=$tmp/o2 QUICK= " "$log"
if PATH=$tmp/bin:$PATH NAPS=$tmp/bin/naps scripts/slurm/submit.sh --bogus 2 >/dev/null 2>&1; then bad "submit: refuses an unknown option"; else ok "submit: refuses an unknown option"; fi

# check.sh: shard headers of 2 sweeps, shard 1 missing one of them
mkdir -p "$tmp/c/shard-0" "$tmp/c/shard-1" "$tmp/c/shard-2"
for k in 0 1 2; do touch "$tmp/c/shard-$k/a.shard-$k-of-3.json"; done
touch "$tmp/c/shard-0/b.shard-0-of-3.json" "$tmp/c/shard-2/b.shard-2-of-3.json"
set +e
out=$(FIGURES="x/a.toml x/b.toml" QUICK=1 CPUS_PER_TASK=2 scripts/slurm/check.sh "$tmp/c" 3); rc=$?
set -e
[[ $rc == 1 ]] && ok "check: exit 1 while a shard is unfinished" || bad "check: exit $rc, not 1"
expect_in "check: names the unfinished shard" "unfinished shards: 1" "$out"
expect_in "check: its rerun line repeats FIGURES, QUICK, the CPUs" "FIGURES='x/a.toml x/b.toml' QUICK=1 SHARDS=3 OUT=$tmp/c sbatch --array=1 --cpus-per-task=2 --export=ALL scripts/slurm/sweep.sbatch" "$out"
touch "$tmp/c/shard-1/b.shard-1-of-3.json"
if out=$(FIGURES="x/a.toml x/b.toml" scripts/slurm/check.sh "$tmp/c" 3); then ok "check: exit 0 when complete"; else bad "check: not complete: $out"; fi
expect_in "check: counts shards and sweeps" "3 of 3 shards finished (2 sweeps each)" "$out"

# same-bytes.sh
mkdir -p "$tmp/m" "$tmp/u/.points"
for f in x.csv x.svg x.missions.csv x.json; do echo "$f" > "$tmp/m/$f"; cp "$tmp/m/$f" "$tmp/u/$f"; done
echo resume-state > "$tmp/u/.points/p"
if out=$(scripts/slurm/same-bytes.sh "$tmp/m" "$tmp/u"); then ok "same-bytes: identical outputs pass (.points/ ignored)"; else bad "same-bytes: $out"; fi
expect_in "same-bytes: counts the files" "PASS: 4 files byte-identical" "$out"
printf 'y' >> "$tmp/u/x.svg"
if scripts/slurm/same-bytes.sh "$tmp/m" "$tmp/u" >/dev/null; then bad "same-bytes: a changed byte passed"; else ok "same-bytes: a changed byte fails"; fi
cp "$tmp/m/x.svg" "$tmp/u/x.svg"; rm "$tmp/u/x.json"
if scripts/slurm/same-bytes.sh "$tmp/m" "$tmp/u" >/dev/null; then bad "same-bytes: a missing file passed"; else ok "same-bytes: a missing file fails"; fi
rm -f "$tmp/m"/*
if scripts/slurm/same-bytes.sh "$tmp/m" "$tmp/u" >/dev/null 2>&1; then bad "same-bytes: an empty merge passed"; else ok "same-bytes: an empty merge fails"; fi

echo "slurm-scripts: $passed passed, $failed failed"
(( failed == 0 ))
