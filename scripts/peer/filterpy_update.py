#!/usr/bin/env python3
"""One EKF update in filterpy, on the numbers printed by the Rust example
`crates/ekf/examples/update_timing.rs`, timed the same way.

Usage: filterpy_update.py --input RUST.json [--out PY.json] [--reps N]

The input holds the prior x, P (35-dimensional: robot + 16 features), the
range-bearing measurement z of one feature, R, and the Rust posterior. This
script builds `filterpy.kalman.ExtendedKalmanFilter(dim_x=35, dim_z=2)`, sets
x and P, and calls `update(z, HJacobian, Hx, R, residual=wrapped)`:

- filterpy's update (filterpy 2.0.0, filterpy/kalman/EKF.py): H = HJacobian(x);
  PHT = P Hᵀ; S = H PHT + R; SI = scipy.linalg.inv(S); K = PHT SI;
  y = residual(z, Hx(x)); x += K y; I_KH = I − K H;
  P = I_KH P I_KHᵀ + K R Kᵀ  — the Joseph form, evaluated densely (O(n³));
  then it deep-copies z and copies x, P into x_post, P_post.
- naps-ekf's update (SlamState::joint_innovation + update): the same H, ẑ
  and S; K from the Cholesky factor of S instead of an explicit inverse; the
  Joseph form expanded as P − K Mᵀ − M Kᵀ + (K S) Kᵀ with M = P Hᵀ touching
  only the 5 non-zero columns of H (O(n²k)); the heading of x wrapped to
  (−π, π]; P symmetrised exactly (lower triangle mirrored).
  Algebraically identical; the results differ by rounding only.

The residual passed to filterpy wraps the bearing (as naps-ekf does); the
default np.subtract would give the same number here (bearings near 0).

Also timed, for reference: the same dense algebra in plain numpy without
filterpy's bookkeeping (`numpy_dense_ns`), and naps-ekf's expanded form in
numpy (`numpy_expanded_ns`).
"""

import argparse
import json
import math
import sys
import time

import numpy as np
from filterpy.kalman import ExtendedKalmanFilter


def wrap(a):
    """Wrap to (-pi, pi]."""
    r = math.remainder(a, 2.0 * math.pi)
    return math.pi if r == -math.pi else r


def make_model(fo):
    """Hx and HJacobian of a range-bearing measurement of the feature at state offset fo."""

    def hx(x):
        dx, dy = x[fo, 0] - x[0, 0], x[fo + 1, 0] - x[1, 0]
        return np.array([[math.hypot(dx, dy)], [wrap(math.atan2(dy, dx) - x[2, 0])]])

    def hjac(x):
        dx, dy = x[fo, 0] - x[0, 0], x[fo + 1, 0] - x[1, 0]
        q = dx * dx + dy * dy
        r = math.sqrt(q)
        h = np.zeros((2, x.shape[0]))
        h[0, 0], h[0, 1], h[0, 2] = -dx / r, -dy / r, 0.0
        h[1, 0], h[1, 1], h[1, 2] = dy / q, -dx / q, -1.0
        h[0, fo], h[0, fo + 1] = dx / r, dy / r
        h[1, fo], h[1, fo + 1] = -dy / q, dx / q
        return h

    return hx, hjac


def residual(a, b):
    y = a - b
    y[1, 0] = wrap(y[1, 0])
    return y


def time_ns(batches, reps, f):
    """The fastest over batches of the mean thread CPU ns per call of f over
    reps calls (thread CPU time and the fastest batch, as the Rust side: the
    machine is shared, and interference only ever adds time)."""
    for _ in range(reps):
        f()
    best = float("inf")
    for _ in range(batches):
        t = time.thread_time_ns()
        for _ in range(reps):
            f()
        best = min(best, (time.thread_time_ns() - t) / reps)
    return best


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--input", required=True)
    ap.add_argument("--out")
    ap.add_argument("--reps", type=int, default=500)
    ap.add_argument("--batches", type=int, default=15)
    args = ap.parse_args()

    d = json.load(open(args.input))
    n = d["dim"]
    fo = d["feature_offset"]
    x0 = np.array(d["x"], dtype=float).reshape(n, 1)
    p0 = np.array(d["P"], dtype=float).reshape(n, n)
    z = np.array(d["z"], dtype=float).reshape(2, 1)
    R = np.array(d["R"], dtype=float).reshape(2, 2)
    hx, hjac = make_model(fo)

    kf = ExtendedKalmanFilter(dim_x=n, dim_z=2)

    def reset():
        kf.x = x0.copy()
        kf.P = p0.copy()

    def one_update():
        reset()
        kf.update(z, hjac, hx, R=R, residual=residual)

    one_update()
    x_post = kf.x.ravel().tolist()
    p_post = kf.P.ravel().tolist()

    def dense():
        x, P = x0.copy(), p0.copy()
        H = hjac(x)
        PHT = P @ H.T
        S = H @ PHT + R
        K = PHT @ np.linalg.inv(S)
        x = x + K @ residual(z, hx(x))
        I_KH = np.eye(n) - K @ H
        return x, I_KH @ P @ I_KH.T + K @ R @ K.T

    idx = [0, 1, 2, fo, fo + 1]

    def expanded():
        x, P = x0.copy(), p0.copy()
        H = hjac(x)
        M = P[:, idx] @ H[:, idx].T
        S = H[:, idx] @ M[idx, :] + R
        L = np.linalg.cholesky(S)
        K = np.linalg.solve(L.T, np.linalg.solve(L, M.T)).T
        x = x + K @ residual(z, hx(x))
        KS = K @ S
        P = P - K @ M.T - M @ K.T + KS @ K.T
        return x, np.tril(P) + np.tril(P, -1).T

    reset_ns = time_ns(args.batches, args.reps, reset)
    filterpy_ns = time_ns(args.batches, args.reps, one_update) - reset_ns
    copy_ns = time_ns(args.batches, args.reps, lambda: (x0.copy(), p0.copy()))
    dense_ns = time_ns(args.batches, args.reps, dense) - copy_ns
    expanded_ns = time_ns(args.batches, args.reps, expanded) - copy_ns

    out = {
        "implementation": "filterpy",
        "filterpy": __import__("filterpy").__version__,
        "numpy": np.__version__,
        "python": sys.version.split()[0],
        "dim": n,
        "x_post": x_post,
        "P_post": p_post,
        "dense_check": float(np.max(np.abs(dense()[1].ravel() - np.array(p_post)))),
        "expanded_check": float(np.max(np.abs(expanded()[1].ravel() - np.array(p_post)))),
        "reps": args.reps,
        "batches": args.batches,
        "reset_ns": reset_ns,
        "filterpy_ns": filterpy_ns,
        "numpy_dense_ns": dense_ns,
        "numpy_expanded_ns": expanded_ns,
    }
    text = json.dumps(out, indent=2)
    if args.out:
        open(args.out, "w").write(text + "\n")
        print(
            f"filterpy {out['filterpy']}, {n}-dim state, 1 range-bearing pairing: update {filterpy_ns:.0f} ns "
            f"(plain numpy dense Joseph {dense_ns:.0f} ns, numpy expanded Joseph {expanded_ns:.0f} ns); "
            f"written to {args.out}"
        )
    else:
        print(text)


if __name__ == "__main__":
    main()
