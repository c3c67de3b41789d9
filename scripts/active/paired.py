#!/usr/bin/env python3
"""Paired contrasts of the active-planning sweeps (docs/RESULTS.md, "active planning").

  paired.py MISSIONS.csv "A=point:series" "B=point:series" ...   then pairs "A-B"

Each argument NAME=POINT:SERIES names a (point index, series name) of the per-mission CSV of a
`naps sweep`; each argument "X-Y" prints the paired difference of success X − Y over the
missions both flew: points, 95 % interval from the paired standard error, discordant counts and
McNemar's exact two-sided p. Python standard library only.
"""
import csv
import math
import sys


def mcnemar(b, c):
    n = b + c
    if n == 0:
        return 1.0
    k = min(b, c)
    p = sum(math.comb(n, i) for i in range(k + 1)) / 2 ** n
    return min(1.0, 2 * p)


def main():
    path, args = sys.argv[1], sys.argv[2:]
    rows = list(csv.DictReader(open(path, encoding="utf-8")))
    arms = {}
    for a in args:
        if "=" in a:
            name, spec = a.split("=", 1)
            point, series = spec.split(":", 1)
            arms[name] = {int(r["mission"]): int(r["success"]) for r in rows if r["point"] == point and r["series"] == series}
            v = list(arms[name].values())
            if v:
                p = sum(v) / len(v)
                print(f"{name:12s} n={len(v):5d} success {100 * p:5.1f} %  ± {100 * math.sqrt(p * (1 - p) / len(v)):.1f}")
    for a in args:
        if "=" in a:
            continue
        x, y = a.split("-", 1)
        common = sorted(set(arms[x]) & set(arms[y]))
        d = [arms[x][m] - arms[y][m] for m in common]
        n = len(d)
        mean = sum(d) / n
        se = math.sqrt(sum((v - mean) ** 2 for v in d) / (n - 1) / n) if n > 1 else float("nan")
        b = sum(1 for v in d if v > 0)
        c = sum(1 for v in d if v < 0)
        print(f"{x} − {y}: {100 * mean:+.1f} points [{100 * (mean - 1.96 * se):+.1f}, {100 * (mean + 1.96 * se):+.1f}], "
              f"n = {n}, discordant {b}/{c}, McNemar p = {mcnemar(b, c):.3g}")


if __name__ == "__main__":
    main()
