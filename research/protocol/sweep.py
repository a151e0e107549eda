#!/usr/bin/python3
"""The final reach as a function of the test protocol the paper does not state, by `xcsf-arm
retest` of stored final populations: one reading changed at a time from the defaults (goal
offset, success distance, step budget, start margin, and the controller's null-space gain, which
the paper does not state either), every trial of every source retested.

    /usr/bin/python3 research/protocol/sweep.py --engine build/release/cli/xcsf-arm \\
        --out research/protocol/out results/fig5b/results.h5 results/fig6/results.h5 \\
        results/protocol_oracle/results.h5

For each source, experiment and reading it prints the median, quartiles and worst reach over the
trials (a Markdown table), writes the same as sweep.json into --out, and draws sweep.png: one
panel per protocol option, the median with the quartile band and the worst trial per experiment,
the paper's worst trials (99.1 % Cartesian, 98.9 % egocentric) as lines. Each retest's file is
kept in --out (retest-<source>-<reading>.h5); a reading whose file exists is read from it instead
of retested again.
"""

import argparse
import json
import pathlib
import subprocess
import sys

try:
    import h5py
    import numpy as np
except ImportError as missing:
    sys.exit(f"sweep.py: {missing}; run it with /usr/bin/python3")

# The readings: (option of the test object, or the top-level null_space_gain; values); the
# defaults are goal_offset 0.1, success_distance 0.05, max_steps 300, start_margin 0.1 and
# null_space_gain 0.1 (docs/OPTIONS.md). A default value is retested once per source, without
# changes, and shared by the options.
DEFAULTS = {"goal_offset": 0.1, "success_distance": 0.05, "max_steps": 300, "start_margin": 0.1,
            "null_space_gain": 0.1}
TOP_LEVEL = {"null_space_gain"}  # options of the trial configuration, not of its test object
READINGS = [
    ("goal_offset", [0.025, 0.05, 0.075, 0.1, 0.15]),
    ("success_distance", [0.03, 0.05, 0.07]),
    ("max_steps", [100, 300, 1000]),
    ("start_margin", [0.2, 0.1, 0.0]),  # inner 60 %, 80 %, 100 % of each joint's range
    ("null_space_gain", [0.0, 0.01, 0.03, 0.1]),  # at test time only: learning used 0.1
]
LABELS = {
    "goal_offset": "goal offset (fraction of each joint's range)",
    "success_distance": "success distance (fraction of the arm length)",
    "max_steps": "step budget",
    "start_margin": "start postures: inner share of each joint's range",
    "null_space_gain": "null-space gain s in the test",
}
PAPER_WORST = {"cartesian": 0.991, "egocentric": 0.989}


def reading_name(option, value):
    return f"{option}={value}"


def retest(engine, source, option, value, out_dir, tag):
    default = DEFAULTS[option] == value
    out = out_dir / (f"retest-{tag}-defaults.h5" if default else f"retest-{tag}-{option}-{value}.h5")
    if not out.exists():
        command = [engine, "retest", str(source), "--out", str(out), "--jobs", "0"]
        if not default:
            changes = out_dir / f"test-{option}-{value}.json"
            change = {option: value} if option in TOP_LEVEL else {"test": {option: value}}
            changes.write_text(json.dumps(change) + "\n")
            command += ["--test", str(changes)]
        subprocess.run(command, check=True, stdout=subprocess.DEVNULL)
    rows = {}
    with h5py.File(out, "r") as f:
        for name in json.loads(f.attrs["experiments"]):
            e = f["experiments"][name]
            config = json.loads(e.attrs["config"])
            present = e["present"][()] == 1
            reach = e["reach"][()][present, -1]
            rows[name] = {"task_space": config["task_space"], "learner": config["learner"],
                          "reach": reach.tolist()}
    return rows


def summary(values):
    v = np.asarray(values)
    q1, median, q3 = np.quantile(v, [0.25, 0.5, 0.75])
    return {"median": median, "q1": q1, "q3": q3, "worst": v.min(), "trials": int(v.size)}


def main():
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("sources", nargs="+", type=pathlib.Path)
    parser.add_argument("--engine", default="build/release/cli/xcsf-arm")
    parser.add_argument("--out", type=pathlib.Path, default=pathlib.Path("research/protocol/out"))
    args = parser.parse_args()
    args.out.mkdir(parents=True, exist_ok=True)
    table = []
    for source in args.sources:
        tag = source.parent.name
        for option, values in READINGS:
            for value in values:
                for name, row in retest(args.engine, source, option, value, args.out, tag).items():
                    table.append({"source": str(source), "experiment": name, "option": option,
                                  "value": value, "task_space": row["task_space"],
                                  "learner": row["learner"], **summary(row["reach"])})
    (args.out / "sweep.json").write_text(json.dumps(table, indent=1) + "\n")
    print("| source | experiment | reading | median [q1, q3] % | worst % |")
    print("| --- | --- | --- | --- | --- |")
    for r in table:
        print(f"| {pathlib.Path(r['source']).parent.name} | {r['experiment']} | "
              f"{reading_name(r['option'], r['value'])} | {100 * r['median']:.1f} "
              f"[{100 * r['q1']:.1f}, {100 * r['q3']:.1f}] | {100 * r['worst']:.1f} |")
    draw(table, args.out / "sweep.png")


def draw(table, path):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    fig, axes = plt.subplots(1, len(READINGS), figsize=(4.2 * len(READINGS), 4), sharey=True)
    series = sorted({(pathlib.Path(r["source"]).parent.name, r["experiment"]) for r in table})
    for ax, (option, values) in zip(axes, READINGS):
        for source, experiment in series:
            rows = sorted((r for r in table if r["option"] == option and r["experiment"] ==
                           experiment and pathlib.Path(r["source"]).parent.name == source),
                          key=lambda r: r["value"])
            if not rows:
                continue
            x = [1 - 2 * r["value"] if option == "start_margin" else r["value"] for r in rows]
            label = f"{source}/{experiment}"
            line, = ax.plot(x, [100 * r["median"] for r in rows], marker="o", label=label)
            ax.fill_between(x, [100 * r["q1"] for r in rows], [100 * r["q3"] for r in rows],
                            color=line.get_color(), alpha=0.2)
            ax.plot(x, [100 * r["worst"] for r in rows], linestyle=":", color=line.get_color())
        for space, worst in PAPER_WORST.items():
            ax.axhline(100 * worst, color="grey", linewidth=0.8,
                       linestyle="--" if space == "cartesian" else "-.")
        ax.set_xlabel(LABELS[option])
        ax.grid(alpha=0.3)
    axes[0].set_ylabel("final reach % (median, quartiles; dotted: worst trial)")
    axes[-1].legend(fontsize=7, loc="lower right")
    fig.suptitle("Final reach against the unstated test protocol (paper's worst trials: dashed "
                 "Cartesian 99.1 %, dash-dotted egocentric 98.9 %)", fontsize=9)
    fig.tight_layout()
    fig.savefig(path, dpi=130)
    print(path)


if __name__ == "__main__":
    main()
