#!/usr/bin/python3
"""Scaling plot of a benchmark report (scripts/bench.sh): docs/PERFORMANCE.md's figure.

    /usr/bin/python3 analysis/plot_bench.py results/bench.json --out docs/figures/scaling.png

Left: matching time per call against N for n = 2, 3, 7 condition dimensions (synthetic full
populations, BM_Matching). Right: the control step of the offline test and one learning iteration
of goal babbling against N (learnt 7-DoF populations, Cartesian, BM_ControlStep and
BM_LearningIteration), with the number of fields as labels. Medians of the report's repetitions.
Exit 2 with a message naming the file when it is missing or not a report.
"""
import argparse
import json
import re
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

UNIT = {"ns": 1e-3, "us": 1.0, "ms": 1e3, "s": 1e6}  # to microseconds


def medians(report):
    """{run_name: (microseconds, benchmark row)} of the medians (or the single runs)."""
    out = {}
    single = report.get("repetitions", 1) == 1
    for rows in report["suites"].values():
        for b in rows:
            if b.get("aggregate_name") == "median" or (single and b.get("run_type") == "iteration"):
                out[b["run_name"]] = (b["real_time"] * UNIT[b["time_unit"]], b)
    return out


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("report")
    parser.add_argument("--out", required=True)
    args = parser.parse_args()
    try:
        with open(args.report) as f:
            report = json.load(f)
        rows = medians(report)
    except (OSError, ValueError, KeyError) as e:
        print(f"plot_bench.py: {args.report}: not a benchmark report of scripts/bench.sh ({e})",
              file=sys.stderr)
        return 2

    fig, (left, right) = plt.subplots(1, 2, figsize=(10, 4), layout="constrained")
    for n in (2, 3, 7):
        points = sorted((int(m.group(1)), t) for name, (t, _) in rows.items()
                        if (m := re.fullmatch(rf"BM_Matching/n:{n}/N:(\d+)", name)))
        if points:
            left.plot(*zip(*points), marker="o", label=f"n = {n}")
    left.set(xscale="log", yscale="log", xlabel="N (maximum population)",
             ylabel="time per call (us)", title="matching, synthetic full populations")
    if left.lines:
        left.legend()

    for bench, label in (("BM_ControlStep", "control step (test)"),
                         ("BM_LearningIteration", "learning iteration")):
        points = []
        for name, (t, b) in rows.items():
            m = re.fullmatch(rf"{bench}/space:0/N:(\d+)/trained:\d+/joints:7", name)
            if m:
                points.append((int(m.group(1)), t, b.get("macro", float("nan"))))
        points.sort()
        if points:
            xs, ts, macro = zip(*points)
            right.plot(xs, ts, marker="o", label=label)
            for x, t, k in zip(xs, ts, macro):
                right.annotate(f"{k:.0f}", (x, t), textcoords="offset points", xytext=(4, -10),
                               fontsize=7)
    right.set(xscale="log", yscale="log", xlabel="N (maximum population)",
              ylabel="time (us)", title="learnt 7-DoF populations (labels: fields)")
    if right.lines:
        right.legend()
    fig.suptitle(f"xcsf-arm benchmarks, commit {report.get('commit', '?')}, "
                 f"medians of {report.get('repetitions', '?')}")
    fig.savefig(args.out, dpi=120)
    print(args.out)
    return 0


if __name__ == "__main__":
    sys.exit(main())
