#!/usr/bin/env python3
"""How often the turn between the two passes disorients the robot (thesis §4.3.3).

The thesis guesses that leaving the field for the turn-around "probably cause[s] the robot to
get slightly disoriented (2% or 3% of the simulations)". This measures it from mission traces
(`naps mission --trace`, docs/OUTPUT.md "Mission trace"), per scorer, on missions 0..N-1 of the
baseline:

* a step is *in the field* when the true position lies within the bounding box of the true
  features ([choice]: no margin; the survey's turns lie 1.5 spacings outside it);
* *pass 1* is the first run of consecutive in-field survey steps, *pass 2* the next one (a
  mission without a second pass — it ended or started seeking first — is left out);
* the ML is *consistent* at a step when `consistent_rank == 0`: its whole association history
  so far matched no detection to a feature it did not come from (new features allowed);
* a mission is **disoriented by the turn** when the ML is consistent at the last step of pass 1
  and not consistent at the first step of pass 2 with a detection (its first associations after
  the turn) [choice]; *lost during pass 2* is the looser reading, not consistent at pass 2's last
  step.

Usage: scripts/disorientation.py NAPS_BINARY MISSIONS [SCORER ...]   (default scorers: pos naps)
Prints one line per scorer: counts, rates with Wilson 95 % intervals, and success among them.
"""
import json
import os
import subprocess
import sys
import tempfile

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from stats import wilson  # noqa: E402  (scripts/stats.py)


def passes(trace):
    """The in-field survey runs of steps, in order (lists of step dicts)."""
    xs = [f[0] for f in trace["world"]["true_features"]]
    ys = [f[1] for f in trace["world"]["true_features"]]
    lo_x, hi_x, lo_y, hi_y = min(xs), max(xs), min(ys), max(ys)
    runs, current = [], []
    for s in trace["steps"]:
        p = s["true_pose"]
        inside = lo_x <= p["x"] <= hi_x and lo_y <= p["y"] <= hi_y and not s["seeking"]
        if inside:
            current.append(s)
        elif current:
            runs.append(current)
            current = []
    if current:
        runs.append(current)
    return runs


def judge(trace):
    """(has two passes, disoriented by the turn, lost during pass 2, success)."""
    runs = passes(trace)
    success = bool(trace["record"]["success"])
    if len(runs) < 2:
        return (False, False, False, success)
    one, two = runs[0], runs[1]
    consistent_before = one[-1]["consistent_rank"] == 0
    seen = [s for s in two if s["detections"]]
    first_after = seen[0] if seen else two[-1]
    disoriented = consistent_before and first_after["consistent_rank"] != 0
    lost = consistent_before and two[-1]["consistent_rank"] != 0
    return (True, disoriented, lost, success)


def main(argv):
    if len(argv) < 3:
        sys.exit(__doc__)
    naps, n = argv[1], int(argv[2])
    scorers = argv[3:] or ["pos", "naps"]
    with tempfile.TemporaryDirectory() as tmp:
        out = os.path.join(tmp, "trace.json")
        for scorer in scorers:
            rows = []
            for m in range(n):
                subprocess.run([naps, "mission", "--mission", str(m), "--scorer", scorer, "--trace", out],
                               check=True, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL,
                               env={**os.environ, "RAYON_NUM_THREADS": "1"})
                with open(out) as f:
                    rows.append(judge(json.load(f)))
            two = [r for r in rows if r[0]]
            k_dis = sum(r[1] for r in two)
            k_lost = sum(r[2] for r in two)
            succ_dis = sum(r[3] for r in two if r[1])
            lo, hi = wilson(k_dis, len(two))
            llo, lhi = wilson(k_lost, len(two))
            print(f"{scorer}: {len(two)} of {n} missions with two passes; disoriented by the turn "
                  f"{k_dis} ({100*k_dis/max(len(two),1):.1f} % [{100*lo:.1f}, {100*hi:.1f}]), of them "
                  f"{succ_dis} successful; lost during pass 2 {k_lost} "
                  f"({100*k_lost/max(len(two),1):.1f} % [{100*llo:.1f}, {100*lhi:.1f}])")


if __name__ == "__main__":
    main(sys.argv)
