#!/usr/bin/python3
"""Compares two studies' results.h5 experiment by experiment, trial by trial where seeds match.

    /usr/bin/python3 analysis/compare.py BASE.h5 VARIANT.h5 [--experiment NAME | BASE_NAME=NAME]
                                         [--at ITERATION] [--variant-at ITERATION]
                                         [--format markdown|plain]

For a variant of a study (research/variants/ keeps the study seed and experiment names, so trial
k of both has the same seed) it prints, per experiment and at one offline test point (default the
final one): the reach (%), the path efficiency and the receptive fields (macro-classifiers) of
each side as median [q1, q3] and min, max over the present trials; then the paired change
(variant - base, over the trials whose seeds occur on both sides): its median and in how many
pairs the variant is higher, lower or equal, with the Wilcoxon signed-rank test; and the
Mann-Whitney U test over all present trials of each side (it needs no pairing). Both tests give
z from the normal approximation with tie correction (zero differences dropped, as Wilcoxon did;
positive: the variant is higher) and the two-sided p, exact up to 50 trials a side (the
permutation distribution given the ties: every sign pattern, or every split of the pooled trials,
equally likely), else the normal approximation's, marked ~. Fields are also given as mean ± sample
SD, the paper's format.

Experiments are matched by name (those both files have, in the base file's order), or named with
--experiment (repeatable): NAME for the same name on both sides, BASE_NAME=NAME for different
ones, so two experiments of one study compare with the file given twice.
--variant-at takes the variant's values at another test point than the base's (default: --at's):
relearning after a body change against learning afresh on the changed body compares the same
number of iterations on the new body, e.g. a study of configs/adaptation/ with its change at
250,000: `compare.py R.h5 R.h5 --experiment scratch=xcsf --at 10000 --variant-at 260000`.
Exit codes: 0 done, 2 bad input (a missing or foreign file, an experiment one side lacks, an
--at or --variant-at that is not a test point of its side); the message names it and nothing is
printed.

Run it with /usr/bin/python3 (Debian's python3-numpy and python3-h5py).
"""

import argparse
import json
import math
import sys

try:
    import numpy as np

    from results_file import EXIT_BAD_INPUT, Experiment, InputError, open_results
    from tables import markdown, mean_sd, plain
except ImportError as missing:
    sys.exit(f"compare.py: {missing}; run it with /usr/bin/python3 (apt-get install "
             "python3-numpy python3-h5py)")

HEADER = ["quantity", "base median [q1, q3]", "base min, max", "variant median [q1, q3]",
          "variant min, max", "change median", "higher / lower / equal", "Wilcoxon z, p",
          "Mann-Whitney z, p"]


# -- statistics -------------------------------------------------------------------------------

def average_ranks(values):
    """Ranks 1..n of `values`, tied values sharing their average rank."""
    values = np.asarray(values, dtype=float)
    order = np.argsort(values, kind="stable")
    ranks = np.empty(values.size)
    i = 0
    while i < values.size:
        j = i
        while j + 1 < values.size and values[order[j + 1]] == values[order[i]]:
            j += 1
        ranks[order[i:j + 1]] = 0.5 * (i + j) + 1.0
        i = j + 1
    return ranks


def tie_term(values):
    """Sum of t^3 - t over the groups of t tied values."""
    _, counts = np.unique(np.asarray(values, dtype=float), return_counts=True)
    return float(np.sum(counts.astype(float) ** 3 - counts))


def two_sided_p(z):
    return math.erfc(abs(z) / math.sqrt(2.0))


# Up to this many values a side (pairs for Wilcoxon) p is exact; beyond, the normal approximation.
EXACT_LIMIT = 50


def doubled_ranks(values):
    """average_ranks() times 2: integers (an average rank is a multiple of 1/2)."""
    return np.rint(2.0 * average_ranks(values)).astype(np.int64)


def wilcoxon_exact_p(differences):
    """Two-sided exact p of the Wilcoxon signed-rank test: the probability, with every sign
    equally likely +/- given the ranks of |d| (ties keep their average ranks, zeros dropped),
    of a W+ at least as far from its mean as the observed one. None when no difference is
    non-zero or there are more than EXACT_LIMIT."""
    d = np.asarray(differences, dtype=float)
    d = d[d != 0.0]
    if d.size == 0 or d.size > EXACT_LIMIT:
        return None
    ranks = doubled_ranks(np.abs(d))
    total = int(ranks.sum())
    # dist[s]: probability that the doubled W+ is s.
    dist = np.zeros(total + 1)
    dist[0] = 1.0
    for r in ranks:
        shifted = np.zeros_like(dist)
        shifted[r:] = dist[:dist.size - r]
        dist = 0.5 * (dist + shifted)
    observed = abs(2 * int(ranks[d > 0].sum()) - total)
    far = np.abs(2 * np.arange(total + 1) - total) >= observed
    return min(1.0, float(dist[far].sum()))


def mann_whitney_exact_p(base, variant):
    """Two-sided exact p of the Mann-Whitney test: the probability, over every equally likely
    choice of which len(variant) of the pooled values are the variant's (ties keep their average
    ranks), of a variant rank sum at least as far from its mean as the observed one. None when a
    side is empty or has more than EXACT_LIMIT values."""
    a = np.asarray(base, dtype=float)
    b = np.asarray(variant, dtype=float)
    n1, n2 = a.size, b.size
    if n1 == 0 or n2 == 0 or n1 > EXACT_LIMIT or n2 > EXACT_LIMIT:
        return None
    ranks = doubled_ranks(np.concatenate([a, b]))
    total = int(ranks.sum())
    n = n1 + n2
    # ways[k, s]: number of k-subsets of the ranks seen so far with doubled rank sum s.
    ways = np.zeros((n2 + 1, total + 1))
    ways[0, 0] = 1.0
    for r in ranks:
        ways[1:, r:] += ways[:-1, :total + 1 - r].copy()
    sums = np.arange(total + 1)
    observed = abs(n * int(ranks[n1:].sum()) - n2 * total)
    far = np.abs(n * sums - n2 * total) >= observed
    return min(1.0, float(ways[n2, far].sum() / math.comb(n, n2)))


def wilcoxon_z(differences):
    """Wilcoxon signed-rank z of paired differences (zeros dropped, tie-corrected variance), or
    None when no difference is non-zero. Positive when the positive differences dominate."""
    d = np.asarray(differences, dtype=float)
    d = d[d != 0.0]
    n = d.size
    if n == 0:
        return None
    ranks = average_ranks(np.abs(d))
    w_plus = float(ranks[d > 0].sum())
    mean = n * (n + 1) / 4.0
    variance = n * (n + 1) * (2 * n + 1) / 24.0 - tie_term(np.abs(d)) / 48.0
    if variance <= 0.0:
        return None
    return (w_plus - mean) / math.sqrt(variance)


def mann_whitney_z(base, variant):
    """Mann-Whitney z of `variant` against `base` (tie-corrected), or None when it is undefined
    (a side without values, or every value equal). Positive when the variant tends higher."""
    a = np.asarray(base, dtype=float)
    b = np.asarray(variant, dtype=float)
    n1, n2 = a.size, b.size
    if n1 == 0 or n2 == 0:
        return None
    both = np.concatenate([a, b])
    total = n1 + n2
    u = float(average_ranks(both)[n1:].sum()) - n2 * (n2 + 1) / 2.0
    correction = tie_term(both) / (total * (total - 1)) if total > 1 else 0.0
    variance = n1 * n2 / 12.0 * ((total + 1) - correction)
    if variance <= 0.0:
        return None
    return (u - n1 * n2 / 2.0) / math.sqrt(variance)


# -- the numbers of one side --------------------------------------------------------------------

class Side:
    """One experiment of one file at one test point: per present trial its seed and values."""

    def __init__(self, exp, at, role, option="--at"):
        self.exp = exp
        iterations = exp.test_iterations()
        if iterations.size == 0:
            raise InputError(f"{exp.file.filename}: experiment {exp.name} has no offline tests")
        if at is None:
            self.column = iterations.size - 1
        else:
            hits = np.flatnonzero(iterations == at)
            if hits.size == 0:
                raise InputError(
                    f"{option} {at}: not a test point of experiment {exp.name} in the {role} file "
                    f"{exp.file.filename} (its test points: {describe_points(iterations)})")
            self.column = int(hits[0])
        self.iteration = int(iterations[self.column])
        self.seeds = [int(s) for s in exp.group["trial_seeds"][()][exp.present]]
        if len(set(self.seeds)) != len(self.seeds):
            raise InputError(f"{exp.file.filename}: experiment {exp.name} has repeated trial "
                             "seeds: its trials cannot be paired by seed")
        self.values = {"reach": 100.0 * exp.series("reach")[:, self.column],
                       "path_efficiency": exp.series("path_efficiency")[:, self.column],
                       "fields": self.fields()}

    def fields(self):
        """Macro-classifiers at the test iteration: the final population's at the final test
        point, else the learning curve's point at that iteration (None if it has none)."""
        if self.column == self.exp.test_iterations().size - 1:
            return self.exp.final_fields().astype(float)
        curve = self.exp.curve_iterations()
        hits = np.flatnonzero(curve == self.iteration)
        if hits.size == 0:
            return None
        return self.exp.series("macro")[:, int(hits[0])].astype(float)


def describe_points(iterations):
    if iterations.size > 2:
        steps = np.diff(iterations)
        if np.all(steps == steps[0]):
            return f"{iterations[0]} to {iterations[-1]} every {steps[0]}"
    return ", ".join(str(int(i)) for i in iterations)


# -- formatting -------------------------------------------------------------------------------

def number(x, decimals):
    return "n/a" if x is None or not np.isfinite(x) else f"{x:.{decimals}f}"


def spread(values, decimals):
    if values is None or values.size == 0:
        return "n/a", "n/a"
    q1, median, q3 = np.quantile(values, [0.25, 0.5, 0.75])
    return (f"{number(median, decimals)} [{number(q1, decimals)}, {number(q3, decimals)}]",
            f"{number(values.min(), decimals)}, {number(values.max(), decimals)}")


def test_cell(z, exact_p):
    """"z, p" with the exact p, or "z, ~p" with the normal approximation's when there is none."""
    if z is None:
        return "n/a"
    p = exact_p if exact_p is not None else two_sided_p(z)
    mark = "" if exact_p is not None else "~"
    return f"{z:.2f}, {mark}{p:.3f}" if p >= 0.001 else f"{z:.2f}, {mark}{p:.1e}"


def wilcoxon_cell(d):
    return test_cell(wilcoxon_z(d), wilcoxon_exact_p(d))


def mann_whitney_cell(a, b):
    return test_cell(mann_whitney_z(a, b), mann_whitney_exact_p(a, b))


def quantity_row(label, key, decimals, base, variant, pairs):
    a, b = base.values[key], variant.values[key]
    cells = [label, *spread(a, decimals), *spread(b, decimals)]
    if a is None or b is None or not pairs:
        return cells + ["n/a", "n/a", "n/a",
                        "n/a" if a is None or b is None else mann_whitney_cell(a, b)]
    # Rounded, so that changes equal in the stored numbers tie although their float differences
    # differ in the last bits (100 x share differences).
    d = np.round(np.array([b[j] - a[i] for i, j in pairs]), 9)
    counts = f"{int((d > 0).sum())} / {int((d < 0).sum())} / {int((d == 0).sum())}"
    return cells + [number(float(np.median(d)), decimals), counts, wilcoxon_cell(d),
                    mann_whitney_cell(a, b)]


# -- main -------------------------------------------------------------------------------------

def experiments(f):
    return {n: Experiment(f, n, n) for n in json.loads(f.attrs["experiments"])}


def name_pairs(requested, base, variant, base_path, variant_path):
    """[(base name, variant name)] from --experiment, or the names both files have."""
    if not requested:
        pairs = [(n, n) for n in base if n in variant]
        if not pairs:
            raise InputError(
                f"no experiment name is in both files ({base_path}: {', '.join(base) or 'none'}; "
                f"{variant_path}: {', '.join(variant) or 'none'}); pair two with --experiment "
                "BASE_NAME=VARIANT_NAME")
        return pairs
    pairs = []
    for r in requested:
        b, _, v = r.partition("=")
        v = v or b
        for name, side, path in ((b, base, base_path), (v, variant, variant_path)):
            if name not in side:
                raise InputError(f"--experiment {r}: {path} has no experiment {name!r} "
                                 f"(it has {', '.join(side) or 'none'})")
        pairs.append((b, v))
    return pairs


def compare(base_exp, variant_exp, at, variant_at, table):
    base = Side(base_exp, at, "base")
    variant = Side(variant_exp, variant_at, "variant",
                   "--at" if variant_at == at else "--variant-at")
    index = {s: i for i, s in enumerate(base.seeds)}
    pairs = [(index[s], j) for j, s in enumerate(variant.seeds) if s in index]
    title = (base_exp.name if base_exp.name == variant_exp.name
             else f"{base_exp.name} (base) against {variant_exp.name} (variant)")
    lines = [f"### {title}", ""]
    when = (f"at {base.iteration} iterations" if base.iteration == variant.iteration
            else f"at {base.iteration} (base) and {variant.iteration} (variant) iterations: the "
                 "test points differ")
    lines.append(f"Trials present: base {len(base.seeds)}, variant {len(variant.seeds)}; "
                 f"{len(pairs)} paired by seed; {when}.")
    if not base.seeds or not variant.seeds:
        lines.append("A side has no present trial: nothing to compare.")
    elif not pairs:
        lines.append("No trial seed occurs on both sides: only the unpaired test applies.")
    lines.append("")
    rows = [quantity_row("reach %", "reach", 2, base, variant, pairs),
            quantity_row("path efficiency", "path_efficiency", 3, base, variant, pairs),
            quantity_row("fields", "fields", 0, base, variant, pairs)]
    lines.append(table(HEADER, rows))
    lines.append("")
    lines.append(f"Fields mean ± SD: base {mean_sd(base.values['fields'])}, variant "
                 f"{mean_sd(variant.values['fields'])}.")
    if base.values["fields"] is None or variant.values["fields"] is None:
        lines.append("(fields n/a: the learning curve has no point at this iteration; its "
                     "record_interval does not divide it)")
    return "\n".join(lines)


def main(argv=None):
    parser = argparse.ArgumentParser(
        description="Compares two studies' experiments at one offline test point: reach, path "
                    "efficiency and fields per side, the paired change by trial seed (Wilcoxon "
                    "signed-rank) and the unpaired Mann-Whitney test.")
    parser.add_argument("base", metavar="BASE.h5", help="the reference study's results.h5")
    parser.add_argument("variant", metavar="VARIANT.h5", help="the variant's results.h5")
    parser.add_argument("--experiment", action="append", default=[], metavar="NAME[=NAME]",
                        help="an experiment to compare (repeatable); BASE_NAME=VARIANT_NAME "
                             "pairs different names; default: every name both files have")
    parser.add_argument("--at", type=int, metavar="ITERATION",
                        help="the offline test point (default: each experiment's final one)")
    parser.add_argument("--variant-at", type=int, metavar="ITERATION",
                        help="the variant's offline test point, when it differs from the base's "
                             "(default: --at)")
    parser.add_argument("--format", choices=["markdown", "plain"], default="markdown",
                        help="table format (default markdown)")
    args = parser.parse_args(argv)
    variant_at = args.at if args.variant_at is None else args.variant_at
    files = []
    try:
        base_file = open_results(args.base)
        files.append(base_file)
        variant_file = open_results(args.variant)
        files.append(variant_file)
        base, variant = experiments(base_file), experiments(variant_file)
        pairs = name_pairs(args.experiment, base, variant, args.base, args.variant)
        table = markdown if args.format == "markdown" else plain
        sections = [compare(base[b], variant[v], args.at, variant_at, table) for b, v in pairs]
        studies = (base_file.attrs["study"], variant_file.attrs["study"])
    except InputError as e:
        print(f"compare.py: {e}", file=sys.stderr)
        return EXIT_BAD_INPUT
    finally:
        for f in files:
            f.close()
    print(f"Base: study {studies[0]} ({args.base}); variant: study {studies[1]} "
          f"({args.variant})")
    print()
    print("\n\n".join(sections))
    print()
    print("change: variant - base over the trials paired by seed; z > 0: the variant is higher; "
          f"p: two-sided, exact (given the ties) up to {EXACT_LIMIT} trials a side; ~p: the "
          "normal approximation with tie correction, beyond.")
    return 0


if __name__ == "__main__":
    sys.exit(main())
