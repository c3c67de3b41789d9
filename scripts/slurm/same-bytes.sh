#!/usr/bin/env bash
# Whether a merged sharded sweep is byte-identical to the unsharded run.
#
#   scripts/slurm/same-bytes.sh MERGED UNSHARDED
#
# Compares the output files at the top of both directories (NAME.csv,
# NAME.svg, NAME.missions.csv, NAME.json; the unsharded run's .points/ is its
# resume state, not an output): both must hold the same file names and each
# file must be the same bytes (cmp). Prints one line per file; exit 0 when all
# are identical, 1 otherwise, 2 on a usage error. Needs no Slurm.
set -euo pipefail

usage="usage: same-bytes.sh MERGED UNSHARDED"
[[ "${1:-}" == -h || "${1:-}" == --help ]] && { sed -n '2,/^set -euo/p' "$0" | sed '$d; s/^# \{0,1\}//'; exit 0; }
MERGED=${1:?$usage}
UNSHARDED=${2:?$usage}
for d in "$MERGED" "$UNSHARDED"; do
    [[ -d "$d" ]] || { echo "same-bytes: no directory $d" >&2; exit 2; }
done

files() { find "$1" -mindepth 1 -maxdepth 1 -type f -printf '%f\n' | LC_ALL=C sort; }
mapfile -t merged < <(files "$MERGED")
mapfile -t unsharded < <(files "$UNSHARDED")
if (( ${#merged[@]} == 0 )); then
    echo "same-bytes: $MERGED holds no output files" >&2
    exit 1
fi
bad=0
if [[ "${merged[*]}" != "${unsharded[*]}" ]]; then
    echo "DIFFERENT FILE SETS: $MERGED has [${merged[*]}], $UNSHARDED has [${unsharded[*]}]"
    bad=1
fi
for f in "${merged[@]}"; do
    [[ -f "$UNSHARDED/$f" ]] || continue
    if cmp -s "$MERGED/$f" "$UNSHARDED/$f"; then
        echo "identical  $f ($(wc -c < "$MERGED/$f") bytes)"
    else
        echo "DIFFERENT  $f: $(cmp "$MERGED/$f" "$UNSHARDED/$f" 2>&1 || true)"
        bad=1
    fi
done
if (( bad )); then
    echo "FAIL: $MERGED is not byte-identical to $UNSHARDED"
    exit 1
fi
echo "PASS: ${#merged[@]} files byte-identical"
