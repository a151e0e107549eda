#!/usr/bin/python3
"""How long learning afresh on a changed body takes to reach the level that relearning starts from.

    /usr/bin/python3 research/adaptation/fresh_to_level.py RESULTS.h5 [--relearner xcsf]
                                                           [--fresh scratch]

For a study of configs/adaptation/ with a learn-from-scratch experiment: per trial (paired by the
study's shared seeds), the first test at which the fresh learner's level (the mean of 5
consecutive tests, as results.h5's recovery group defines it, docs/RESULTS.md) is within 1 point
of the relearner's level before its first change (`recovery/reach_before`). Prints the quartiles
over the trials, "never" counted as beyond the end, beside the relearner's own recovery
iterations. The two are tested at different spacings in configs/adaptation/ (the fresh learner
every 10,000 iterations, so its answer is a multiple of 10,000 and a level spans 40,000; the
relearner every 1,000 for 20,000 after the change, a level spanning 4,000): an early chance hit is
likelier for the relearner. Run it with /usr/bin/python3 (Debian's python3-numpy and python3-h5py).
"""

import argparse
import sys

import h5py
import numpy as np

LEVEL_TESTS = 5


def first_at_level(iterations, reach, level):
    """The first test iteration from which the mean of LEVEL_TESTS tests is >= level - 1 point."""
    for j in range(len(iterations) - LEVEL_TESTS + 1):
        if reach[j:j + LEVEL_TESTS].mean() >= level - 0.01 - 1e-12:
            return float(iterations[j])
    return np.inf


def quartiles(values):
    q = np.quantile(values, [0.25, 0.5, 0.75])  # inf sorts last: "never" is beyond the end
    text = ["never" if np.isinf(x) or np.isnan(x) else f"{x:,.0f}" for x in q]
    return f"{text[1]} [{text[0]}, {text[2]}] ({int(np.isinf(values).sum())} of {values.size} never)"


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("results", help="a study's results.h5")
    parser.add_argument("--relearner", default="xcsf", help="the experiment with the change")
    parser.add_argument("--fresh", default="scratch", help="the experiment on the changed body")
    args = parser.parse_args()
    with h5py.File(args.results, "r") as f:
        e = f["experiments"]
        relearner, fresh = e[args.relearner], e[args.fresh]
        if list(relearner["trial_seeds"][()]) != list(fresh["trial_seeds"][()]):
            sys.exit(f"{args.results}: the two experiments' trials have different seeds")
        present = relearner["present"][()].astype(bool) & fresh["present"][()].astype(bool)
        level = relearner["recovery"]["reach_before"][()][:, 0]
        back = relearner["recovery"]["recovery_iterations"][()][:, 0]
        iterations, reach = fresh["test_iterations"][()], fresh["reach"][()]
        afresh = np.array([first_at_level(iterations, reach[i], level[i])
                           for i in np.flatnonzero(present)])
        back = np.where(np.isnan(back[present]), np.inf, back[present])
    print(f"{args.results}: {present.sum()} paired trials")
    print(f"  {args.relearner}, iterations after the change until back at its level: "
          f"{quartiles(back)}")
    print(f"  {args.fresh}, iterations from 0 until at that level: {quartiles(afresh)}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
