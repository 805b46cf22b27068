#!/usr/bin/env python3
"""bound_under_null.py [--bound PTS] PAIRED.md...: how a target that is exactly as good as its
float policy would fare against acceptance 3's per-cell bound (issue 5: success within PTS = 5
points per condition), given the discordant pairs of `dpga eval --paired` reports.

Under that hypothesis quantization changes only which rollouts succeed, so each discordant pair
(one side succeeds, the other fails) is float-only or target-only with probability 1/2
(McNemar's null). For a cell with n pairs and d discordant ones the difference is
(2k - d) / n * 100 points, k ~ Binomial(d, 1/2). Prints per cell the exact chance of falling
outside the bound and McNemar's exact two-sided p; then the expected number of cells outside,
the chance that none is, and the pooled McNemar p over all cells."""
import argparse
import sys
from math import comb


def cells(path):
    """(label, pairs, float-only, target-only) per table row of a paired.md"""
    out = []
    try:
        lines = open(path).read().splitlines()
    except OSError as e:
        sys.exit(f"error: {path}: {e.strerror}")
    header = None
    for line in lines:
        cols = [c.strip() for c in line.strip().strip("|").split("|")]
        if "A only" in cols:
            header = cols
            continue
        if header is None or len(cols) != len(header) or set(cols[0]) <= {"-"}:
            continue
        r = dict(zip(header, cols))
        out.append((f"{path}: {r['Correction']} {r['Condition']}", int(r["Pairs"]), int(r["A only"]),
                    int(r["B only"])))
    if not out:
        sys.exit(f"error: {path}: no paired table (a `dpga eval --paired` report)")
    return out


def prob(d, event):
    """P(event(|2k - d|)), k ~ Binomial(d, 1/2): |2k - d| is the float-only / target-only gap"""
    return sum(comb(d, k) for k in range(d + 1) if event(abs(2 * k - d))) / 2 ** d


def two_sided(d, at_least):
    """McNemar's exact two-sided p: P(|2k - d| >= at_least)"""
    return prob(d, lambda gap: gap >= at_least)


ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
ap.add_argument("--bound", type=float, default=5.0, help="points (5)")
ap.add_argument("reports", nargs="+")
a = ap.parse_args()
probs, fo, to, outside = [], 0, 0, 0
for path in a.reports:
    for label, n, fl, tg in cells(path):
        d = fl + tg
        # outside the bound: |2k - d| / n * 100 > bound, i.e. |2k - d| > bound * n / 100
        p_out = prob(d, lambda gap: gap * 100 > a.bound * n)
        diff = (tg - fl) * 100 / n
        outside += abs(tg - fl) * 100 > a.bound * n
        probs.append(p_out)
        fo, to = fo + fl, to + tg
        print(f"{label}: {n} pairs, float-only {fl}, target-only {tg}, target - float {diff:+.1f}: "
              f"P(outside {a.bound:g} | same success) {p_out:.3f}, McNemar p {two_sided(d, abs(tg - fl)):.3f}")
none = 1.0
for p in probs:
    none *= 1 - p
print(f"{len(probs)} cells, {outside} outside {a.bound:g} points; if the target were exactly as good: "
      f"{sum(probs):.2f} expected outside, P(none outside) {none:.3f}; pooled float-only {fo}, target-only {to}, "
      f"McNemar p {two_sided(fo + to, abs(to - fo)):.3f}")
