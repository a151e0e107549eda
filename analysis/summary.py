#!/usr/bin/python3
"""Prints the final numbers of a study's results.h5 as a table (Markdown or plain text).

    /usr/bin/python3 analysis/summary.py RESULTS.h5 [RESULTS.h5 ...] [--format markdown|plain]

One row per experiment, at its final offline test point (the last column of the stored series):
  trials       present trials / trials per experiment
  iterations   learning iterations at the final test point
  reach        median [q1, q3] and worst (minimum over trials) of the reach share, in %
  path eff.    the same for the path efficiency (mean over reached tasks)
  fields       receptive fields (macro-classifiers) of the final populations (after condensation
               when the configuration runs it): mean +- sample standard deviation over the
               present trials (ddof = 1; "n/a" for one trial)
The quartiles are those stored in the file (numpy's default method over the present trials;
docs/RESULTS.md). When experiments record the single movement (paper section 4.4), a second table
gives per experiment the step at which the goal was reached (median [min, max] over the trials that
reached it) and how many trials never reached it. When experiments change the body during a trial
(`events`), a third table gives per experiment and event the reach level just before it (the mean
of the last five tests), at the first test after it and at its lowest (the lowest mean of five
consecutive tests), the iterations until the level is back within 1 point of the level before
(median [q1, q3] over the trials that recover, and how many never do), and the learning share and
fields before and after (medians; the "recovery" group of docs/RESULTS.md).
Exit codes: 0 done, 2 bad input (a missing or unreadable file).

Run it with /usr/bin/python3 (Debian's python3-numpy and python3-h5py).
"""

import argparse
import json
import sys
import textwrap

try:
    import numpy as np

    from results_file import EXIT_BAD_INPUT, InputError, load
    from tables import markdown, mean_sd, plain
except ImportError as missing:
    sys.exit(f"summary.py: {missing}; run it with /usr/bin/python3 (apt-get install "
             "python3-numpy python3-h5py)")

HEADER = ["experiment", "task space", "N", "trials", "iterations",
          "reach median [q1, q3] %", "reach worst %",
          "path eff. median [q1, q3]", "path eff. worst", "fields mean ± SD"]
RECOVERY_NOTES = ("reach before: the mean of the last five tests before the event; after: the "
                  "first test from the event on (nothing relearnt); low: the lowest mean of five "
                  "consecutive tests starting within the window after the event; recovery: the "
                  "first test from which the mean of five is back within 1 point of before "
                  "(quartiles over trials; never: trials in which it is not).")
MOVEMENT_HEADER = ["experiment", "movements", "reached at t median [min, max]", "not reached"]
RECOVERY_HEADER = ["experiment", "event", "at", "reach before %", "reach after %", "reach low %",
                   "recovery iterations median [q1, q3]", "never", "learning share before / after",
                   "fields before / after"]
NOTES = ("reach: share of test tasks reached; path eff.: straight-line over travelled distance, "
         "mean over reached tasks; worst: the minimum over trials; fields: macro-classifiers of "
         "the final populations, mean ± sample SD (ddof = 1) over the present trials.")


def percent(x):
    return "n/a" if not np.isfinite(x) else f"{100.0 * x:.2f}"


def ratio(x):
    return "n/a" if not np.isfinite(x) else f"{x:.3f}"


def quartiles(q, fmt):
    """'median [q1, q3]' of a 5-row quantile column."""
    return f"{fmt(q[2])} [{fmt(q[1])}, {fmt(q[3])}]"


def row(exp):
    """The table row of one experiment (strings)."""
    n = exp.population_bound if exp.learner == "xcsf" else exp.learner
    trials = f"{exp.present_count()}/{exp.trials}"
    iterations = exp.test_iterations()
    if not exp.has_tests():
        return [exp.label, exp.task_space, str(n), trials, "n/a", "n/a", "n/a", "n/a", "n/a",
                "n/a"]
    reach = exp.stored_quantiles("reach")[:, -1]
    efficiency = exp.stored_quantiles("path_efficiency")[:, -1]
    return [exp.label, exp.task_space, str(n), trials, str(int(iterations[-1])),
            quartiles(reach, percent), percent(reach[0]),
            quartiles(efficiency, ratio), ratio(efficiency[0]),
            mean_sd(exp.final_fields())]


def movement_row(exp):
    """The single-movement row of one experiment, or None when it records none."""
    trials = exp.moved_trials()
    if not trials:
        return None
    steps = np.array([int(exp.movement(t).attrs["reached_at"]) for t in trials])
    reached = steps[steps >= 0]
    when = "n/a"
    if reached.size:
        when = f"{np.median(reached):g} [{reached.min()}, {reached.max()}]"
    return [exp.label, str(len(trials)), when, str(int((steps < 0).sum()))]


def recovery_rows(exp):
    """One row per body change of an experiment (empty without events)."""
    group = exp.group.get("recovery")
    if group is None:
        return []
    rows = []
    present = exp.present
    for k, event in enumerate(exp.config["events"]):
        def column(name):
            return group[name][()][present, k]

        def median(name, fmt):
            values = column(name)
            values = values[np.isfinite(values)]
            return fmt(np.median(values)) if values.size else "n/a"

        back = column("recovery_iterations")
        recovered = back[np.isfinite(back)]
        when = "n/a"
        if recovered.size:
            q1, q2, q3 = np.quantile(recovered, [0.25, 0.5, 0.75])
            when = f"{q2:g} [{q1:g}, {q3:g}]"
        change = ", ".join(f"{key} {json.dumps(value)}" for key, value in event["change"].items())
        rows.append([exp.label, change, str(event["at"]),
                     quartiles(group["reach_before_quantiles"][:, k], percent),
                     quartiles(group["reach_after_quantiles"][:, k], percent),
                     quartiles(group["reach_low_quantiles"][:, k], percent), when,
                     f"{int((~np.isfinite(back)).sum())} of {back.size}",
                     median("learning_share_before", ratio) + " / "
                     + median("learning_share_after", ratio),
                     median("fields_before", lambda x: f"{x:g}") + " / "
                     + median("fields_after", lambda x: f"{x:g}")])
    return rows


def main(argv=None):
    parser = argparse.ArgumentParser(
        description="Prints per experiment the final reach and path efficiency (median, "
                    "quartiles, worst trial) and the final receptive fields (mean ± SD).")
    parser.add_argument("results", nargs="+", metavar="RESULTS.h5", help="a study's results.h5")
    parser.add_argument("--format", choices=["markdown", "plain"], default="markdown",
                        help="table format (default markdown)")
    args = parser.parse_args(argv)
    try:
        files, exps = load(args.results)
    except InputError as e:
        print(f"summary.py: {e}", file=sys.stderr)
        return EXIT_BAD_INPUT
    studies = ", ".join(f"{f.attrs['study']} ({f.filename}"
                        + ("" if f.attrs["complete"] else ", partial") + ")" for f in files)
    table = markdown if args.format == "markdown" else plain
    print(f"Study {studies}: final offline test of each experiment")
    print()
    print(table(HEADER, [row(e) for e in exps]))
    print()
    print(textwrap.fill(NOTES, width=100))
    movements = [r for r in (movement_row(e) for e in exps) if r is not None]
    if movements:
        print()
        print("Single movement (paper section 4.4): the first step within the success distance")
        print()
        print(table(MOVEMENT_HEADER, movements))
    recoveries = [r for e in exps for r in recovery_rows(e)]
    if recoveries:
        print()
        print("Body changes: reach before, right after and at its lowest after each event, and "
              "the recovery")
        print()
        print(table(RECOVERY_HEADER, recoveries))
        print()
        print(textwrap.fill(RECOVERY_NOTES, width=100))
    for f in files:
        f.close()
    return 0


if __name__ == "__main__":
    sys.exit(main())
