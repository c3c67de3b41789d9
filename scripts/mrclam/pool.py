#!/usr/bin/env python3
"""Pools `naps mrclam run --json` reports of the same setting flown robot by robot.

A long setting (the global localization of docs/REALDATA.md) is flown one robot
per process, so that each finished robot is kept; this script gives the pooled
numbers the report would have printed for `--robots 2,3,5` in one run:

* per estimator: runs, success (Wilson 95 %), tube-level success, success
  against the truth, final tube and cluster precision (pooled counts), the
  median ATE over every run;
* per pair: the paired success difference with its standard error
  sqrt(b + c - (b - c)^2 / n) / n (scripts/stats.py, as
  crates/experiment/src/stats.rs), from the summed 2x2 tables, and McNemar's exact p; the
  final tube and cluster precision differences over segments, as the report
  computes them (crates/realdata/src/report.rs).

A run's draw (map and start) comes from its index in the run's list of runs,
which counts across the robots of one `--robots` list: a robot flown alone
draws differently from the same robot inside `--robots 2,3,5`. Settings that
are to be paired run by run (`--versus`) must be flown robot by robot both.

With `--versus`, the reports after it are a second setting flown on the same
draws (the same robots, segments and seeds: another profile, say); each
estimator's success is then also paired across the two settings run by run,
matched on (robot, segment, seed).

Usage: scripts/mrclam/pool.py REPORT.json[.xz] [REPORT.json ...] [--versus REPORT.json ...]
"""
import json
import lzma
import math
import os
import sys

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), ".."))
from stats import Z95, mcnemar, paired, wilson  # noqa: E402  (scripts/stats.py)


def load(path):
    """A report, plain or xz-compressed (`.json.xz`, as committed in docs/results/mrclam/)."""
    opener = lzma.open if path.endswith(".xz") else open
    with opener(path, "rt") as f:
        return json.load(f)


def paired_line(label, wins):
    """`wins`: (a, b) success pairs; the paired difference a - b with its interval."""
    n = len(wins)
    bb = sum(1 for a, b in wins if a and not b)
    cc = sum(1 for a, b in wins if b and not a)
    d, lo, hi = paired(bb, cc, n)
    return (f"{label}: success {100*d:+.1f} points [{100*lo:+.1f}, {100*hi:+.1f}], "
            f"McNemar p = {mcnemar(bb, cc):.3f} (n {n}; {bb} / {cc} discordant)")


def versus(first, second):
    """Each estimator's success paired across two pooled settings, run by run."""
    def runs(paths):
        out = {}
        for p in paths:
            for row in load(p)["rows"]:
                out[(row["estimator"], row["robot"], row["segment"], row["seed"])] = row["score"]["success"]
        return out
    a, b = runs(first), runs(second)
    for e in dict.fromkeys(k[0] for k in a):
        keys = [k for k in a if k[0] == e and k in b]
        if keys:
            print(paired_line(f"{e}: first setting - second", [(a[k], b[k]) for k in keys]))


def main(paths):
    if "--versus" in paths:
        k = paths.index("--versus")
        first, second = paths[:k], paths[k + 1:]
        main(first)
        print()
        main(second)
        print()
        versus(first, second)
        return
    reports = [load(p) for p in paths]
    settings = {json.dumps({k: v for k, v in r["setting"].items()}, sort_keys=True) for r in reports}
    if len(settings) != 1:
        sys.exit(f"error: the reports were flown with different settings: {sorted(settings)}")
    rows = [row for r in reports for row in r["rows"]]
    estimators = list(dict.fromkeys(row["estimator"] for row in rows))
    print(f"pooled {len(paths)} reports: {', '.join(paths)}")
    print(f"{'estim.':8} {'runs':>5} {'success% [95%]':>22} {'succTube%':>10} {'succGT%':>8} "
          f"{'prec%':>6} {'cluster%':>9} {'ATE m':>6}")
    for e in estimators:
        mine = [row for row in rows if row["estimator"] == e]
        n = len(mine)
        s = sum(row["score"]["success"] for row in mine)
        st = sum(row["score"]["success_tube"] for row in mine)
        sg = sum(row["score"]["success_gt"] for row in mine)
        matched = sum(row["score"]["final"]["matched"] for row in mine)
        correct = sum(row["score"]["final"]["correct"] for row in mine)
        cluster = sum(row["score"]["final"]["correct_cluster"] for row in mine)
        # As the report's quantile: a dead run's ATE is infinite; element round((n - 1) / 2) of the sorted list.
        ates = sorted(float("inf") if row["score"]["ate"] is None else row["score"]["ate"] for row in mine)
        lo, hi = wilson(s, n)
        ate = ates[math.floor((len(ates) - 1) * 0.5 + 0.5)] if ates else float("nan")
        print(f"{e:8} {n:5} {100*s/n:6.1f} [{100*lo:5.1f},{100*hi:5.1f}] {100*st/n:10.1f} "
              f"{100*sg/n:8.1f} {100*correct/max(matched,1):6.1f} {100*cluster/max(matched,1):9.1f} {ate:6.2f}")
    by_run = {(row["estimator"], row["robot"], row["segment"], row["seed"]): row for row in rows}
    pairs = {}
    for r in reports:
        for p in r["paired"]:
            key = (p["a"], p["b"])
            acc = pairs.setdefault(key, {"both": 0, "only_a": 0, "only_b": 0, "neither": 0})
            for k in acc:
                acc[k] += p["success"][k]
    for (a, b), t in pairs.items():
        n = sum(t.values())
        if n == 0:
            continue
        bb, cc = t["only_a"], t["only_b"]
        d, lo, hi = paired(bb, cc, n)
        print(f"{a} - {b}: success {100*d:+.1f} points [{100*lo:+.1f}, {100*hi:+.1f}], "
              f"McNemar p = {mcnemar(bb, cc):.3f} (n {n}; only {a} {bb}, only {b} {cc})")
        # As the report: per segment the mean of the runs' differences of final precision, then the
        # mean over segments with its standard error (sample sd / sqrt(segments)).
        for what, key in (("tube precision", "correct"), ("cluster precision", "correct_cluster")):
            seg = {}
            for (e, robot, segment, seed), row in by_run.items():
                other = by_run.get((b, robot, segment, seed))
                if e != a or other is None:
                    continue
                fa, fb = row["score"]["final"], other["score"]["final"]
                if fa["matched"] == 0 or fb["matched"] == 0:
                    continue
                diff = fa[key] / fa["matched"] - fb[key] / fb["matched"]
                seg.setdefault((robot, segment), []).append(diff)
            means = [sum(v) / len(v) for v in seg.values()]
            if len(means) > 1:
                m = sum(means) / len(means)
                sd = math.sqrt(sum((x - m) ** 2 for x in means) / (len(means) - 1))
                h = Z95 * sd / math.sqrt(len(means))
                print(f"    final {what} {100*m:+.1f} points [{100*(m-h):+.1f}, {100*(m+h):+.1f}] "
                      f"(over {len(means)} segments)")


if __name__ == "__main__":
    if len(sys.argv) < 2:
        sys.exit(__doc__)
    main(sys.argv[1:])
