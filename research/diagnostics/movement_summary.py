#!/usr/bin/python3
"""movement_anatomy over trial files: one row per trial and the medians (a Markdown table).

    /usr/bin/python3 research/diagnostics/movement_summary.py results/fig9_10/trials/cartesian/trial-*.h5
        [--tool build/diagnostics/movement_anatomy] [--changes CHANGES.json]

Columns: the step at which the goal is first within the success distance (-1: never), the mean
distance over the 100 steps before the switch, the largest distance from 20 steps after the switch
on, the learnt model's relative Jacobian error along the path (median) before the switch, the
cosine between the hand's motion by the task part of the command and the way to the goal (median
while reaching), the hand motion the learnt null-space command causes (median, m per step, before
and after the switch), and the joint that most often sets the velocity-limit factor before the
switch. --changes merges a JSON object onto every trial's stored configuration first (for example
{"null_space_gain": 0}: the same populations without null-space motion).
"""
import argparse
import json
import statistics
import subprocess


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("trials", nargs="+")
    parser.add_argument("--tool", default="build/diagnostics/movement_anatomy")
    parser.add_argument("--changes")
    args = parser.parse_args()
    rows = []
    for path in args.trials:
        command = [args.tool, path] + (["-", args.changes] if args.changes else [])
        out = subprocess.run(command, check=True, capture_output=True, text=True).stdout
        line = next(l for l in out.splitlines() if l.startswith("json "))
        r = json.loads(line[5:])
        r["trial"] = path.rsplit("/", 1)[-1]
        lim = r["limiting_before"]
        r["limiting"] = f"q{lim.index(max(lim)) + 1} ({max(lim)})" if max(lim) > 0 else "-"
        rows.append(r)
    keys = ["reached_at", "plateau", "largest_after", "error_before", "cosine", "leak_before",
            "leak_after"]
    print("| trial | reached at | distance before the switch (m) | largest after (m) | model error |"
          " cosine | null-space hand motion before / after (m per step) | limiting joint |")
    print("| --- " * 8 + "|")
    for r in rows:
        print(f"| {r['trial']} | {r['reached_at']} | {r['plateau']:.3f} | {r['largest_after']:.3f} |"
              f" {r['error_before']:.2f} | {r['cosine']:.2f} | {r['leak_before']:.4f} /"
              f" {r['leak_after']:.4f} | {r['limiting']} |")
    med = {k: statistics.median(r[k] for r in rows) for k in keys}
    print(f"| median of {len(rows)} | {med['reached_at']:g} | {med['plateau']:.3f} |"
          f" {med['largest_after']:.3f} | {med['error_before']:.2f} | {med['cosine']:.2f} |"
          f" {med['leak_before']:.4f} / {med['leak_after']:.4f} | |")


if __name__ == "__main__":
    main()
