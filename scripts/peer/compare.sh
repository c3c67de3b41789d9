#!/usr/bin/env bash
# Side-by-side of one EKF update: naps-ekf (Rust) against filterpy (Python),
# on the same 35-dimensional state, the same range-bearing measurement, the
# same P, x, z, R. Checks that the posteriors agree to 1e-9 and prints the
# time ratio. Both sides are timed by the calling thread's CPU clock (the
# machine is shared), fastest of several batches. Not part of CI.
#
# Needs: python3 with `pip install filterpy numpy`.
# Usage: scripts/peer/compare.sh [--reps N]   (N: Rust repetitions per batch, default 2000)
set -euo pipefail
cd "$(dirname "$0")/../.."
reps=2000
if [[ "${1:-}" == "--reps" ]]; then reps="$2"; fi
python3 -c 'import filterpy, numpy' 2>/dev/null || {
    echo "error: filterpy and numpy are needed: pip install filterpy numpy" >&2
    exit 2
}
# One BLAS thread: both sides are timed by their thread's CPU clock, and a
# 35 × 35 product gains nothing from more threads anyway.
export OMP_NUM_THREADS=1 OPENBLAS_NUM_THREADS=1 MKL_NUM_THREADS=1
tmp="$(mktemp -d)"
trap 'rm -rf "$tmp"' EXIT
echo "machine: $(grep -m1 'model name' /proc/cpuinfo | cut -d: -f2- | sed 's/^ //'), $(getconf _NPROCESSORS_ONLN) cores; load average:$(uptime | sed 's/.*load average://')"
echo "commit: $(git rev-parse --short HEAD 2>/dev/null || echo unknown)$(git diff --quiet 2>/dev/null || echo ' (dirty tree)')"
cargo run --release --quiet -p naps-ekf --example update_timing -- --reps "$reps" --out "$tmp/rust.json"
python3 scripts/peer/filterpy_update.py --input "$tmp/rust.json" --out "$tmp/py.json"
python3 - "$tmp/rust.json" "$tmp/py.json" <<'PY'
import json, sys
rs, py = (json.load(open(p)) for p in sys.argv[1:3])
tol = 1e-9
def worst(a, b):
    # absolute difference, relative to the entry's size when it exceeds 1
    return max(abs(x - y) / max(1.0, abs(x)) for x, y in zip(a, b))
dx, dp = worst(rs["x_post"], py["x_post"]), worst(rs["P_post"], py["P_post"])
print(f"agreement: posterior mean max diff {dx:.2e}, covariance max diff {dp:.2e} (tolerance {tol:g})")
if not (dx <= tol and dp <= tol):
    print("FAIL: the two posteriors differ", file=sys.stderr)
    sys.exit(1)
full, upd = rs["full_ns"], rs["update_ns"]
print(f"naps-ekf   joint_innovation + update   {full:10.0f} ns   (update alone {upd:.0f} ns)")
print(f"filterpy   ExtendedKalmanFilter.update {py['filterpy_ns']:10.0f} ns   ratio filterpy / naps-ekf = {py['filterpy_ns'] / full:.1f}x")
print(f"numpy      same dense Joseph algebra   {py['numpy_dense_ns']:10.0f} ns   ratio {py['numpy_dense_ns'] / full:.1f}x")
print(f"numpy      naps-ekf's expanded Joseph  {py['numpy_expanded_ns']:10.0f} ns   ratio {py['numpy_expanded_ns'] / full:.1f}x")
PY
