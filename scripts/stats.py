"""The statistics the Python scripts print, as crates/experiment/src/stats.rs computes them.

* `wilson(k, n)`: the Wilson score interval of a rate (`BinomialCount::interval`);
* `paired(b, c, n)`: the paired difference `(b - c)/n` of two series on the same runs, `b` and `c`
  the discordant counts, with its 95 % interval from the standard error
  `sqrt(b + c - (b - c)^2 / n) / n` (`PairedComparison`);
* `mcnemar(b, c)`: McNemar's exact two-sided p-value.

Imported by scripts/disorientation.py and scripts/mrclam/pool.py.
"""
import math

Z95 = 1.959963984540054


def wilson(k, n, z=Z95):
    if n == 0:
        return (0.0, 0.0)
    p = k / n
    d = 1 + z * z / n
    c = p + z * z / (2 * n)
    h = z * math.sqrt(p * (1 - p) / n + z * z / (4 * n * n))
    return (max(0.0, (c - h) / d), min(1.0, (c + h) / d))


def paired(b, c, n, z=Z95):
    """`(d, lo, hi)`: the paired difference and its interval."""
    d = (b - c) / n
    se = math.sqrt(max(0.0, b + c - (b - c) ** 2 / n)) / n
    return (d, d - z * se, d + z * se)


def mcnemar(b, c):
    m = b + c
    if m == 0:
        return 1.0
    k = min(b, c)
    return min(1.0, 2 * sum(math.comb(m, i) for i in range(k + 1)) / 2**m)
