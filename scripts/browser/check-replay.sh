#!/usr/bin/env bash
# The mission replay (`naps mission --html`) in a real browser, headless
# Chromium (Debian's `chromium` package; nothing is installed at run time).
# Run from anywhere:
#
#   scripts/browser/check-replay.sh                        # check every estimator
#   scripts/browser/check-replay.sh --screenshot docs/replay.png   # and keep the picture
#
# For each estimator (pos, naps, ums, nn, jcbb, pf, pf_naps), and for NAPS on the
# active plan (the planner's candidate legs), it writes the
# replay and the trace of mission 0 of seed 1 on the baseline, opens
# file://…#selftest — the page steps its own slider through every step,
# clicks every hypothesis, compares what it drew with its data and writes
# PASS or FAIL into the DOM — and checks the dumped DOM: the verdict, the
# hypotheses drawn per step against the trace, no console error, and at the
# last step every drawn ellipse and true detection where the trace puts it. Then it
# screenshots the NAPS replay at step 9 with hypothesis 3 selected and checks
# the PNG is not blank. Exit 0: all passed; 1: a check failed (the message
# says which); 2: chromium or python3 is missing.
#
# NAPS_BIN=path/to/naps uses that binary; otherwise the release binary is
# built (CARGO_TARGET_DIR is honoured).
set -euo pipefail
cd "$(dirname "$0")/../.."

screenshot=""
while [ $# -gt 0 ]; do
  case "$1" in
    --screenshot) screenshot=${2:?--screenshot needs a file}; shift 2 ;;
    *) echo "check-replay: unknown argument '$1' (usage: $0 [--screenshot FILE.png])" >&2; exit 2 ;;
  esac
done

chromium=${CHROMIUM:-$(command -v chromium || command -v chromium-browser || true)}
if [ -z "$chromium" ]; then
  echo "check-replay: FAIL: no chromium on PATH (Debian: apt-get install chromium)" >&2
  exit 2
fi
command -v python3 >/dev/null || { echo "check-replay: FAIL: no python3 on PATH" >&2; exit 2; }

bin=${NAPS_BIN:-}
if [ -z "$bin" ]; then
  cargo build --release --locked -p naps-cli --quiet
  bin="${CARGO_TARGET_DIR:-target}/release/naps"
fi

tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
browse() { # browse LOG ARGS… — one headless run with its own profile
  local log=$1; shift
  timeout 180 "$chromium" --headless --disable-gpu --no-sandbox --no-first-run --hide-scrollbars \
    --user-data-dir="$tmp/profile" --enable-logging=stderr --v=0 "$@" 2>"$log"
}

failed=0
for scorer in pos naps ums nn jcbb pf pf_naps; do
  "$bin" mission --seed 1 --mission 0 --scorer "$scorer" --html "$tmp/$scorer.html" --trace "$tmp/$scorer.json" >/dev/null
  # Opened at the trace's last step, whose geometry check_replay.py compares with the trace.
  last=$(python3 -c 'import json, sys; print(json.load(open(sys.argv[1]))["steps"][-1]["step"])' "$tmp/$scorer.json")
  if ! browse "$tmp/$scorer.log" --virtual-time-budget=30000 --dump-dom "file://$tmp/$scorer.html#selftest&step=$last" >"$tmp/$scorer.dom"; then
    echo "FAIL  $scorer: chromium exited non-zero:"; tail -5 "$tmp/$scorer.log"; failed=1; continue
  fi
  python3 scripts/browser/check_replay.py dom "$tmp/$scorer.dom" "$tmp/$scorer.json" "$tmp/$scorer.log" || failed=1
done
# The active plan (mission.plan = "active"): the planner's candidate legs at every decision.
printf '[mission]\nplan = "active"\n' >"$tmp/active.toml"
"$bin" mission --seed 1 --mission 0 --scorer naps --config "$tmp/active.toml" --html "$tmp/active.html" --trace "$tmp/active.json" >/dev/null
last=$(python3 -c 'import json, sys; print(json.load(open(sys.argv[1]))["steps"][-1]["step"])' "$tmp/active.json")
if browse "$tmp/active.log" --virtual-time-budget=30000 --dump-dom "file://$tmp/active.html#selftest&step=$last" >"$tmp/active.dom"; then
  python3 scripts/browser/check_replay.py dom "$tmp/active.dom" "$tmp/active.json" "$tmp/active.log" || failed=1
else
  echo "FAIL  active: chromium exited non-zero:"; tail -5 "$tmp/active.log"; failed=1
fi

shot="$tmp/replay.png"
browse "$tmp/shot.log" --window-size=1400,900 --virtual-time-budget=5000 --screenshot="$shot" \
  "file://$tmp/naps.html#step=9&hyp=3" >/dev/null || { echo "FAIL  the screenshot: chromium exited non-zero"; failed=1; }
if [ -f "$shot" ]; then
  python3 scripts/browser/check_replay.py png "$shot" || failed=1
  if [ -n "$screenshot" ]; then cp "$shot" "$screenshot" && echo "      screenshot kept in $screenshot"; fi
else
  echo "FAIL  no screenshot was written"; failed=1
fi

if [ "$failed" -ne 0 ]; then
  echo "check-replay: FAIL (see the lines above)"
  exit 1
fi
echo "check-replay: all passed"
