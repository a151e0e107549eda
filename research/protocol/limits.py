#!/usr/bin/python3
"""Failure rate and the learnt model's Jacobian error against the start posture's distance to the
nearest joint limit, from `xcsf-arm retest SOURCE --tasks TASKS.csv` (one CSV per source).

    /usr/bin/python3 research/protocol/limits.py TASKS.csv [TASKS.csv ...]

The distance of a start posture to a limit is min(x_j, 1 - x_j) of its normalised joint angle x_j
(0 at a limit, 0.5 at the centre of the range; the test draws x_j in [0.1, 0.9] by default). For
each file and experiment it prints, per band of the smallest distance over all joints and per
joint (band of that joint's own distance): the tasks, the failure rate and the median Jacobian
error (NaN-free tasks only).
"""
import csv
import math
import sys
from collections import defaultdict

BANDS = [(0.0, 0.15), (0.15, 0.2), (0.2, 0.3), (0.3, 0.4), (0.4, 0.5)]


def median(values):
    v = sorted(values)
    if not v:
        return math.nan
    k = len(v) // 2
    return v[k] if len(v) % 2 else 0.5 * (v[k - 1] + v[k])


def band_of(d):
    for lo, hi in BANDS:
        if lo <= d < hi:
            return (lo, hi)
    return BANDS[-1]


def main(paths):
    for path in paths:
        rows = defaultdict(list)
        with open(path) as f:
            for r in csv.DictReader(f):
                rows[r["experiment"]].append(r)
        for experiment, tasks in rows.items():
            joints = sorted((k for k in tasks[0] if k.startswith("x")), key=lambda k: int(k[1:]))
            print(f"\n{path}: {experiment} ({len(tasks)} tasks)")
            print("| nearest limit (any joint) | tasks | failed % | median Jacobian error |")
            print("| --- | --- | --- | --- |")
            groups = defaultdict(list)
            for r in tasks:
                d = min(min(float(r[j]), 1 - float(r[j])) for j in joints)
                groups[band_of(d)].append(r)
            for band in BANDS:
                g = groups.get(band, [])
                if not g:
                    continue
                failed = sum(r["reached"] == "0" for r in g) / len(g)
                errors = [float(r["jacobian_error"]) for r in g if r["jacobian_error"] != "nan"]
                print(f"| [{band[0]:.2f}, {band[1]:.2f}) | {len(g)} | {100 * failed:.1f} | "
                      f"{median(errors):.3f} |")
            print("| joint | failed % within 0.15 of a limit | beyond 0.3 | median error within "
                  "0.15 | beyond 0.3 |")
            print("| --- | --- | --- | --- | --- |")
            for j in joints:
                near = [r for r in tasks if min(float(r[j]), 1 - float(r[j])) < 0.15]
                far = [r for r in tasks if min(float(r[j]), 1 - float(r[j])) >= 0.3]
                rate = lambda g: 100 * sum(r["reached"] == "0" for r in g) / max(1, len(g))
                err = lambda g: median([float(r["jacobian_error"]) for r in g
                                        if r["jacobian_error"] != "nan"])
                print(f"| q{j[1:]} | {rate(near):.1f} | {rate(far):.1f} | {err(near):.3f} | "
                      f"{err(far):.3f} |")


if __name__ == "__main__":
    if len(sys.argv) < 2:
        sys.exit(__doc__)
    main(sys.argv[1:])
