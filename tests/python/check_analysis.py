#!/usr/bin/python3
"""ctest checks of analysis/plot.py, analysis/summary.py and analysis/compare.py.

    /usr/bin/python3 tests/python/check_analysis.py study --engine XCSF_ARM --source REPO
    /usr/bin/python3 tests/python/check_analysis.py bad-input --source REPO

study: runs a tiny study through the real CLI (7-DoF Cartesian and egocentric experiments with the
single movement, a 2-DoF Cartesian and a 3-DoF egocentric one, 3 trials each), a partial one
(2 of 3 trials, merged, an experiment of the same name without the movement) and a one-trial one
(the same experiment name again, for two files at once), then plot.py and
summary.py on their results.h5: every expected figure is written (PNG, and PDF with --pdf),
non-empty and of its format, nothing else is, what has no data is skipped with a message, and
every number of the summary tables equals the one recomputed here from the per-trial datasets
with h5py (not from the stored quantiles the scripts read). compare.py: its rank tests against
hand-computed answers (with and without ties), a study against itself (every pair equal), against
a variant with the same seed and experiment names (every printed number recomputed from the
per-trial datasets, pairs by seed), two experiments of one file, and its refusals (exit 2). And one
trial of the study rerun alone with `xcsf-arm trial` (its configuration and seed from the file)
gives the study's numbers.
bad-input: a missing path, a directory, a text file, an HDF5 file of another kind, a trial file
and an output directory that cannot be created: exit code 2 and a message naming the path.

Run it with /usr/bin/python3; without numpy, h5py or matplotlib it exits 77 (ctest: skipped).
"""

import argparse
import importlib
import itertools
import json
import os
import re
import subprocess
import sys
import tempfile

SKIP = 77
try:
    import h5py
    import numpy as np

    importlib.import_module("matplotlib")  # for plot.py
except ImportError as missing:
    print(f"SKIP: {missing}; run with /usr/bin/python3 (apt-get install python3-numpy "
          "python3-h5py python3-matplotlib)")
    sys.exit(SKIP)

MAGIC = {"png": b"\x89PNG\r\n\x1a\n", "pdf": b"%PDF-"}
MOVEMENT = {"enabled": True, "steps": 60, "switch_at": 30}
FLOAT = r"-?\d+(?:\.\d+)?"


class Check:
    def __init__(self, source):
        self.source = source
        self.failures = []

    def expect(self, condition, what):
        if not condition:
            self.failures.append(what)
        return condition

    def script(self, name, *args):
        path = os.path.join(self.source, "analysis", name)
        p = subprocess.run([sys.executable, path, *args], capture_output=True, text=True,
                           timeout=300)
        return p.returncode, p.stdout, p.stderr


# -- the tiny studies -------------------------------------------------------------------------

def tiny_manifests(source):
    arms = os.path.join(source, "configs", "arms")
    base = {"iterations": 2000, "record_interval": 250, "test": {"interval": 500, "tasks": 10},
            "xcsf": {"max_population": 100}}
    full = {"study": "analysis_full", "seed": 3, "trials": 3, "base": base, "experiments": [
        {"name": "cart7", "config": {"task_space": "cartesian", "movement": MOVEMENT}},
        {"name": "ego7", "config": {"task_space": "egocentric", "movement": MOVEMENT}},
        {"name": "cart2", "config": {"arm": os.path.join(arms, "paper2dof.json"),
                                     "task_space": "cartesian"}},
        {"name": "ego3", "config": {"arm": os.path.join(arms, "paper3dof.json"),
                                    "task_space": "egocentric"}}]}
    partial = {"study": "analysis_partial", "seed": 4, "trials": 3, "base": base,
               "experiments": [{"name": "cart7", "config": {"task_space": "cartesian"}}]}
    other = dict(partial, study="analysis_other", seed=5, trials=1)
    return full, partial, other


def events_manifest():
    """Two body changes, XCSF beside the stale oracle on shared seeds; five tests or more
    before and after each change, so that every recovery measure is a number."""
    base = {"iterations": 4000, "record_interval": 250, "xcsf": {"max_population": 100},
            "test": {"interval": 250, "tasks": 10, "after_event_interval": 125,
                     "after_event_span": 500},
            "events": [{"at": 1500, "change": {"tool": [0.1, 0, 0]}},
                       {"at": 2750, "change": {"joint_lock": {"joint": "q4", "angle": 1.0}}}]}
    return {"study": "analysis_events", "seed": 6, "trials": 3, "shared_seeds": True,
            "base": base, "experiments": [{"name": "xcsf"},
                                          {"name": "stale", "config": {"learner": "stale_oracle"}}]}


def check_events(c, engine, work):
    """plot.py draws the body-change figure; summary.py's recovery table gives the stored
    medians of results.h5's recovery group."""
    path = run_engine(engine, work, events_manifest())
    stems = expected_figures(["xcsf", "stale"], {}) | {"body_changes_analysis_events"}
    check_plot(c, [path], os.path.join(work, "plots_events"), stems, ["png"],
               skipped=["fig9_10 movement"])
    rc, stdout, stderr = c.script("summary.py", path, "--format", "plain")
    if not c.expect(rc == 0, f"summary.py {path}: exit {rc}\n{stderr}"):
        return
    rows = [line for line in stdout.splitlines() if line.startswith(("xcsf ", "stale "))]
    recovery = [line for line in rows if "tool [" in line or "joint_lock {" in line]
    c.expect(len(recovery) == 4, f"summary.py {path}: recovery rows {recovery}")
    with h5py.File(path, "r") as f:
        for row in recovery:
            name = row.split()[0]
            k = 0 if "tool" in row else 1
            for measure in ("reach_before", "reach_after", "reach_low"):
                q = f["experiments"][name]["recovery"][measure + "_quantiles"][:, k]
                c.expect(np.isfinite(q).all(), f"{path}: {measure} of {name} event {k}: {q}")
                want = f"{100 * q[2]:.2f} [{100 * q[1]:.2f}, {100 * q[3]:.2f}]"
                c.expect(want in row, f"summary.py {path}: {row!r} lacks {measure} {want}")


def variant_manifest(full):
    """The full study's 7-DoF experiments with a smaller null-space gain: same seed and names,
    so trial k has the seed of the full study's trial k."""
    exps = [{"name": e["name"], "config": dict(e["config"], null_space_gain=0.01)}
            for e in full["experiments"] if e["name"] in ("cart7", "ego7")]
    return dict(full, study="analysis_variant", experiments=exps)


def run_engine(engine, work, manifest, trials=None):
    path = os.path.join(work, manifest["study"] + ".json")
    with open(path, "w") as f:
        json.dump(manifest, f)
    out = os.path.join(work, manifest["study"])
    cmd = [engine, "run", path, "--out", out, "--jobs", "2", "--quiet"]
    if trials:
        cmd += ["--trials", trials]
    commands = [cmd] + ([[engine, "merge", out]] if trials else [])
    for command in commands:
        p = subprocess.run(command, capture_output=True, text=True, timeout=300)
        if p.returncode != 0:
            raise RuntimeError(f"{' '.join(command)}: exit {p.returncode}\n{p.stdout}{p.stderr}")
    return os.path.join(out, "results.h5")


# -- plot.py ----------------------------------------------------------------------------------

def expected_figures(names, per_kind):
    """File stems of plot.py: per_kind maps 'curve', 'fields', 'movement' to experiment labels."""
    stems = {"fig5_6_offline_performance", "fig8_extents", "fig8_extents_stretch"}
    stems |= {f"fig4_learning_curve_{n}" for n in names}
    stems |= {f"fig7_receptive_fields_{n}" for n in per_kind.get("fields", [])}
    stems |= {f"fig9_10_movement_{n}" for n in per_kind.get("movement", [])}
    return stems


def check_plot(c, results, out, stems, formats, skipped=(), extra=()):
    args = [*results, "--out", out, *extra] + (["--pdf"] if "pdf" in formats else [])
    rc, stdout, stderr = c.script("plot.py", *args)
    where = f"plot.py {' '.join(args)}"
    if not c.expect(rc == 0, f"{where}: exit {rc}\n{stderr}"):
        return
    printed = stdout.split()
    want = {os.path.join(out, f"{s}.{ext}") for s in stems for ext in formats}
    c.expect(set(printed) == want and len(printed) == len(want),
             f"{where}: printed {sorted(printed)}, expected {sorted(want)}")
    on_disk = {os.path.join(out, n) for n in os.listdir(out)}
    c.expect(on_disk == want, f"{where}: wrote {sorted(on_disk)}, expected {sorted(want)}")
    for path in sorted(want & on_disk):
        with open(path, "rb") as f:
            head = f.read(16)
        size = os.path.getsize(path)
        ext = path.rsplit(".", 1)[1]
        c.expect(size > 1000 and head.startswith(MAGIC[ext]),
                 f"{path}: {size} bytes, starts {head!r}: not a {ext} figure")
    for what in skipped:
        c.expect(f"skipped {what}" in stderr, f"{where}: no skip message for {what}:\n{stderr}")
    if not skipped:
        c.expect("skipped" not in stderr, f"{where}: unexpected skip:\n{stderr}")


# -- summary.py -------------------------------------------------------------------------------

def final_numbers(e):
    """What summary.py must print for one experiment, from the per-trial datasets."""
    present = e["present"][()].astype(bool)
    final = {k: e[k][()][present][:, -1] for k in ("reach", "path_efficiency")}
    fields = np.array([e["populations"][f"trial-{t:03d}"].attrs["fields"]
                       for t in np.flatnonzero(present)], dtype=float)
    numbers = {"trials": f"{present.sum()}/{len(present)}",
               "iterations": int(e["test_iterations"][-1]),
               "fields_mean": fields.mean(),
               "fields_sd": fields.std(ddof=1) if fields.size > 1 else None}
    for k, v in final.items():
        scale = 100.0 if k == "reach" else 1.0
        q1, median, q3 = np.quantile(v, [0.25, 0.5, 0.75])
        numbers[k] = [scale * median, scale * q1, scale * q3, scale * v.min()]
    steps = [int(g.attrs["reached_at"]) for g in e.get("movement", {}).values()]
    numbers["movement"] = steps
    return numbers


def close(text, value, what, c):
    """A printed number equals `value` to the printed number of decimals."""
    decimals = len(text.split(".")[1]) if "." in text else 0
    c.expect(abs(float(text) - value) <= 0.5 * 10 ** -decimals + 1e-9,
             f"{what}: printed {text}, the HDF5 gives {value!r}")


def parse_rows(stdout, fmt, header_start):
    """The data rows of the table whose header starts with `header_start`, as lists of cells."""
    lines = stdout.splitlines()
    start = next(i for i, line in enumerate(lines) if line.lstrip("| ").startswith(header_start))
    rows = []
    for line in lines[start + 2:]:
        if not line.strip():
            break
        if fmt == "markdown":
            rows.append([cell.strip() for cell in line.strip().strip("|").split("|")])
        else:
            rows.append(re.split(r"\s{2,}", line.strip()))
    return rows


def check_summary(c, path, fmt):
    rc, stdout, stderr = c.script("summary.py", path, "--format", fmt)
    where = f"summary.py {path} --format {fmt}"
    if not c.expect(rc == 0, f"{where}: exit {rc}\n{stderr}"):
        return
    with h5py.File(path, "r") as f:
        names = json.loads(f.attrs["experiments"])
        expected = {n: final_numbers(f["experiments"][n]) for n in names}
    rows = {r[0]: r for r in parse_rows(stdout, fmt, "experiment  " if fmt == "plain"
                                        else "experiment |")}
    c.expect(sorted(rows) == sorted(names), f"{where}: rows {sorted(rows)}, expected {names}")
    for name, want in expected.items():
        r = rows.get(name)
        if r is None or not c.expect(len(r) == 10, f"{where}: row {r}"):
            continue
        c.expect(r[3] == want["trials"], f"{where}: {name} trials {r[3]} != {want['trials']}")
        c.expect(r[4] == str(want["iterations"]), f"{where}: {name} iterations {r[4]}")
        for col, key in ((5, "reach"), (7, "path_efficiency")):
            printed = re.findall(FLOAT, r[col]) + re.findall(FLOAT, r[col + 1])
            if c.expect(len(printed) == 4, f"{where}: {name} {key} cells {r[col:col + 2]}"):
                for text, value, label in zip(printed, want[key],
                                              ("median", "q1", "q3", "worst")):
                    close(text, value, f"{where}: {name} {key} {label}", c)
        fields = re.findall(FLOAT, r[9])
        sd = want["fields_sd"]
        if c.expect(len(fields) == (1 if sd is None else 2) and " ± " in r[9],
                    f"{where}: {name} fields cell {r[9]!r}"):
            close(fields[0], want["fields_mean"], f"{where}: {name} fields mean", c)
            if sd is None:
                c.expect(r[9].endswith("± n/a"), f"{where}: {name} one trial's SD {r[9]!r}")
            else:
                close(fields[1], sd, f"{where}: {name} fields SD", c)
    moved = {n: w["movement"] for n, w in expected.items() if w["movement"]}
    if not moved:
        c.expect("Single movement" not in stdout, f"{where}: a movement table without movements")
        return
    rows = {r[0]: r for r in parse_rows(stdout, fmt, "experiment  movements" if fmt == "plain"
                                        else "experiment | movements")}
    c.expect(sorted(rows) == sorted(moved), f"{where}: movement rows {sorted(rows)}")
    for name, steps in moved.items():
        r = rows.get(name)
        if r is None:
            continue
        reached = [s for s in steps if s >= 0]
        c.expect(r[1] == str(len(steps)), f"{where}: {name} movements {r[1]}")
        c.expect(r[3] == str(len(steps) - len(reached)), f"{where}: {name} not reached {r[3]}")
        if reached:
            got = [float(x) for x in re.findall(FLOAT, r[2])]
            want = [float(np.median(reached)), min(reached), max(reached)]
            c.expect(got == want, f"{where}: {name} reached at {got}, expected {want}")


# -- compare.py -------------------------------------------------------------------------------

def load_compare(source):
    sys.path.insert(0, os.path.join(source, "analysis"))
    return importlib.import_module("compare")


def check_rank_tests(c, cmp):
    """Known answers worked out by hand (z: normal approximation, tie-corrected variances; exact
    p), the exact p against brute-force enumeration, and the ~p cell beyond EXACT_LIMIT."""
    cases = [
        # d = 1, 2, -3, 4 (0 dropped): W+ = 1 + 2 + 4 = 7, mean 5, variance 4 * 5 * 9 / 24 = 7.5
        ("wilcoxon", cmp.wilcoxon_z([1, 2, -3, 4, 0]), 2 / 7.5 ** 0.5),
        # |d| = 1, 1, 2, 2: ranks 1.5, 1.5, 3.5, 3.5, W+ = 8.5; variance 7.5 - (6 + 6) / 48
        ("wilcoxon ties", cmp.wilcoxon_z([1, -1, 2, 2, 0]), 3.5 / 7.25 ** 0.5),
        # U of (4, 5, 6) against (1, 2, 3) = 15 - 6 = 9, mean 4.5, variance 9 / 12 * 7
        ("mann-whitney", cmp.mann_whitney_z([1, 2, 3], [4, 5, 6]), 4.5 / 5.25 ** 0.5),
        ("mann-whitney reversed", cmp.mann_whitney_z([4, 5, 6], [1, 2, 3]), -4.5 / 5.25 ** 0.5),
        # ranks 1, 3, 3, 3, 5.5, 5.5: U = 14 - 6 = 8; ties 3 and 2: (24 + 6) / 30 = 1, var 4.5
        ("mann-whitney ties", cmp.mann_whitney_z([1, 2, 2], [2, 3, 3]), 3.5 / 4.5 ** 0.5),
    ]
    for what, got, want in cases:
        c.expect(got is not None and abs(got - want) < 1e-12, f"{what}: z {got}, expected {want}")
    c.expect(cmp.wilcoxon_z([0, 0, 0]) is None, "wilcoxon of all-zero differences is not n/a")
    c.expect(cmp.mann_whitney_z([2, 2], [2, 2]) is None, "mann-whitney of equal values not n/a")
    c.expect(cmp.mann_whitney_z([], [1]) is None, "mann-whitney of an empty side is not n/a")
    c.expect(abs(cmp.two_sided_p(1.959963984540054) - 0.05) < 1e-9, "two-sided p of z 1.96")
    # Exact p, worked out by hand: 4 positive differences, W+ = 10 of 16 equally likely sign
    # patterns, as far from the mean 5 only W+ = 0: p = 2/16. Ranks 1-4, W+ = 7: the W+ in
    # {0, 1, 2, 3, 7, 8, 9, 10} (10 of 16 patterns). 3 against 3 separated: 2 of C(6, 3) = 20.
    exact = [
        ("wilcoxon exact", cmp.wilcoxon_exact_p([1, 2, 3, 4]), 2 / 16),
        ("wilcoxon exact mixed", cmp.wilcoxon_exact_p([1, 2, -3, 4, 0]), 10 / 16),
        ("mann-whitney exact", cmp.mann_whitney_exact_p([1, 2, 3], [4, 5, 6]), 2 / 20),
        ("mann-whitney exact reversed", cmp.mann_whitney_exact_p([4, 5, 6], [1, 2, 3]), 2 / 20),
    ]
    for what, got, want in exact:
        c.expect(got is not None and abs(got - want) < 1e-12, f"{what}: p {got}, expected {want}")
    c.expect(cmp.wilcoxon_exact_p([0, 0]) is None, "exact wilcoxon of zero differences not n/a")
    c.expect(cmp.wilcoxon_exact_p(np.arange(1, cmp.EXACT_LIMIT + 2)) is None,
             "exact wilcoxon above EXACT_LIMIT pairs")
    c.expect(cmp.mann_whitney_exact_p([1], np.arange(cmp.EXACT_LIMIT + 1)) is None,
             "exact mann-whitney above EXACT_LIMIT a side")
    c.expect(cmp.mann_whitney_exact_p([], [1]) is None, "exact mann-whitney of an empty side")
    big = cmp.wilcoxon_cell(np.arange(1.0, cmp.EXACT_LIMIT + 2))
    c.expect(big.split(", ")[1].startswith("~"), f"wilcoxon cell beyond EXACT_LIMIT: {big!r}")
    small = cmp.mann_whitney_cell([1, 2, 3], [4, 5, 6])
    c.expect(small == "1.96, 0.100", f"mann-whitney cell of 3 against 3: {small!r}")
    # With ties, against a brute-force enumeration of every sign pattern / every split.
    rng = np.random.default_rng(7)
    for trial in range(20):
        d = rng.integers(-3, 4, size=int(rng.integers(1, 9))).astype(float)
        nz = d[d != 0]
        if nz.size:
            ranks = cmp.average_ranks(np.abs(nz))
            mean = ranks.sum() / 2
            w = ranks[nz > 0].sum()
            hits = sum(abs(sum(r for r, sg in zip(ranks, signs) if sg) - mean) >= abs(w - mean)
                       - 1e-9 for signs in itertools.product([False, True], repeat=nz.size))
            want = hits / 2 ** nz.size
            got = cmp.wilcoxon_exact_p(d)
            c.expect(got is not None and abs(got - want) < 1e-12,
                     f"exact wilcoxon {d.tolist()}: {got}, brute force {want}")
        a = rng.integers(0, 4, size=int(rng.integers(1, 6))).astype(float)
        b = rng.integers(0, 4, size=int(rng.integers(1, 6))).astype(float)
        ranks = cmp.average_ranks(np.concatenate([a, b]))
        mean = b.size * ranks.sum() / ranks.size
        r = ranks[a.size:].sum()
        splits = list(itertools.combinations(range(ranks.size), b.size))
        hits = sum(abs(ranks[list(k)].sum() - mean) >= abs(r - mean) - 1e-9 for k in splits)
        want = hits / len(splits)
        got = cmp.mann_whitney_exact_p(a, b)
        c.expect(got is not None and abs(got - want) < 1e-12,
                 f"exact mann-whitney {a.tolist()} / {b.tolist()}: {got}, brute force {want}")


def compare_sections(stdout):
    """{section title: (intro line, table rows)} of compare.py's markdown output."""
    out = {}
    lines = stdout.splitlines()
    for i, line in enumerate(lines):
        if line.startswith("### "):
            rows = parse_rows("\n".join(lines[i:]), "markdown", "quantity |")
            out[line[4:]] = (lines[i + 2], {r[0]: r for r in rows})
    return out


def side_values(f, name, column):
    """Per present trial (seed -> reach %, path efficiency, fields) at test column `column`."""
    e = f["experiments"][name]
    present = e["present"][()].astype(bool)
    at = e["test_iterations"][column]
    curve = int(np.flatnonzero(e["curve_iterations"][()] == at)[0])
    seeds = e["trial_seeds"][()][present]
    return {int(s): (100.0 * r, p, float(m)) for s, r, p, m in
            zip(seeds, e["reach"][()][present][:, column],
                e["path_efficiency"][()][present][:, column], e["macro"][()][present][:, curve])}


def check_compare_numbers(c, cmp, where, row, base, variant, k, decimals):
    """One quantity's row against the values recomputed from the two files."""
    a = np.array([v[k] for v in base.values()])
    b = np.array([v[k] for v in variant.values()])
    for cells, values in ((row[1:3], a), (row[3:5], b)):
        printed = re.findall(FLOAT, " ".join(cells))
        q1, median, q3 = np.quantile(values, [0.25, 0.5, 0.75])
        want = [median, q1, q3, values.min(), values.max()]
        if c.expect(len(printed) == 5, f"{where}: cells {cells}"):
            for text, value in zip(printed, want):
                close(text, value, f"{where}: {row[0]}", c)
    pairs = [s for s in variant if s in base]
    d = np.round(np.array([variant[s][k] - base[s][k] for s in pairs]), 9)
    close(row[5], float(np.median(d)), f"{where}: {row[0]} change median", c)
    changed = bool(np.any(d != 0))
    counts = f"{(d > 0).sum()} / {(d < 0).sum()} / {(d == 0).sum()}"
    c.expect(row[6] == counts, f"{where}: {row[0]} counts {row[6]!r}, expected {counts!r}")
    for cell, z, p in ((row[7], cmp.wilcoxon_z(d), cmp.wilcoxon_exact_p(d)),
                       (row[8], cmp.mann_whitney_z(a, b), cmp.mann_whitney_exact_p(a, b))):
        if z is None:
            c.expect(cell == "n/a", f"{where}: {row[0]} test {cell!r}, expected n/a")
        else:
            got = re.findall(r"-?\d+(?:\.\d+)?(?:e-?\d+)?", cell)
            if c.expect(len(got) == 2 and p is not None and "~" not in cell,
                        f"{where}: {row[0]} test cell {cell!r} (an exact p expected)"):
                close(got[0], z, f"{where}: {row[0]} z", c)
                close(got[1], p, f"{where}: {row[0]} p", c)
    return changed


def check_compare(c, full_h5, variant_h5, other_h5):
    cmp = load_compare(c.source)
    check_rank_tests(c, cmp)
    # A study against itself: every pair is equal, no signed-rank test.
    rc, stdout, stderr = c.script("compare.py", full_h5, full_h5)
    where = "compare.py FULL FULL"
    if c.expect(rc == 0, f"{where}: exit {rc}\n{stderr}"):
        sections = compare_sections(stdout)
        c.expect(sorted(sections) == ["cart2", "cart7", "ego3", "ego7"],
                 f"{where}: sections {sorted(sections)}")
        for name, (intro, rows) in sections.items():
            c.expect("3 paired by seed" in intro, f"{where}: {name}: {intro!r}")
            for q in ("reach %", "path efficiency", "fields"):
                r = rows.get(q, [])
                c.expect(len(r) == 9 and r[6] == "0 / 0 / 3" and r[7] == "n/a",
                         f"{where}: {name} {q} row {r}")
    # Against the variant: the experiments both have, every number recomputed.
    changed = False
    with h5py.File(full_h5, "r") as fb, h5py.File(variant_h5, "r") as fv:
        last = int(fv["experiments"]["cart7"]["test_iterations"][-1])
        # (options, base column, variant column): --variant-at pairs different test points.
        for options, column, variant_column in (
                ([], -1, -1), (["--at", "500"], 0, 0),
                (["--at", "500", "--variant-at", str(last)], 0, -1)):
            args = [full_h5, variant_h5] + options
            rc, stdout, stderr = c.script("compare.py", *args)
            where = f"compare.py {' '.join(args)}"
            if not c.expect(rc == 0, f"{where}: exit {rc}\n{stderr}"):
                continue
            sections = compare_sections(stdout)
            c.expect(sorted(sections) == ["cart7", "ego7"], f"{where}: {sorted(sections)}")
            for name, (intro, rows) in sections.items():
                c.expect("base 3, variant 2; 2 paired by seed" in intro,
                         f"{where}: {name}: {intro!r}")
                if variant_column != column:
                    c.expect(f"at 500 (base) and {last} (variant) iterations" in intro,
                             f"{where}: {name}: {intro!r}")
                base = side_values(fb, name, column)
                variant = side_values(fv, name, variant_column)
                c.expect(len(variant) == 2 and set(variant) < set(base),
                         f"{where}: {name}: seeds {sorted(variant)} not 2 of {sorted(base)}")
                for k, (q, decimals) in enumerate((("reach %", 2), ("path efficiency", 3),
                                                   ("fields", 0))):
                    if c.expect(len(rows.get(q, [])) == 9, f"{where}: {name} {q} row"):
                        changed |= check_compare_numbers(c, cmp, f"{where}: {name}", rows[q],
                                                         base, variant, k, decimals)
    c.expect(changed, "compare.py against the variant: no paired change differs from 0, so the "
                      "signs and the signed-rank test went unchecked")
    # Two experiments of one file (different seeds: unpaired only), in plain format.
    rc, stdout, stderr = c.script("compare.py", full_h5, full_h5, "--experiment", "cart7=ego7",
                                  "--format", "plain")
    where = "compare.py FULL FULL --experiment cart7=ego7"
    if c.expect(rc == 0, f"{where}: exit {rc}\n{stderr}"):
        c.expect("cart7 (base) against ego7 (variant)" in stdout and "0 paired by seed" in stdout
                 and "only the unpaired test" in stdout, f"{where}:\n{stdout}")
    refusals = [([full_h5, variant_h5, "--experiment", "cart2"], "has no experiment 'cart2'"),
                ([full_h5, variant_h5, "--at", "750"], "--at 750: not a test point"),
                ([full_h5, variant_h5, "--variant-at", "750"], "--variant-at 750: not a test"),
                ([full_h5, other_h5, "--experiment", "cart7=nope"], "has no experiment 'nope'"),
                ([full_h5, other_h5, "--experiment", "ego7"], "has no experiment 'ego7'")]
    for args, why in refusals:
        rc, stdout, stderr = c.script("compare.py", *args)
        c.expect(rc == 2 and why in stderr and not stdout.strip(),
                 f"compare.py {' '.join(args)}: exit {rc}, {stderr!r}, printed {stdout!r}")


# -- one trial of a study, rerun alone -----------------------------------------------------------

def check_trial_rerun(c, engine, work, results):
    """`xcsf-arm trial --config <experiment's config> --seed <trial seed>` reruns a study's trial
    exactly (README: "One trial of a study, alone"); the trial with the largest seed is taken, and
    the study's seeds include one above 2^63 - 1, which the flag once clamped to 2^63 - 1."""
    with h5py.File(results, "r") as f:
        seeds = {n: f["experiments"][n]["trial_seeds"][()] for n in f["experiments"]}
        name = max(seeds, key=lambda n: int(seeds[n].max()))
        e = f["experiments"][name]
        k = int(np.argmax(seeds[name]))
        seed = int(seeds[name][k])
        config = json.loads(e.attrs["config"])
        want = {"reach": e["reach"][k].tolist(), "path_efficiency": e["path_efficiency"][k].tolist(),
                "macro": int(e["macro"][k][-1])}
    c.expect(seed > 2 ** 63 - 1, f"{results}: no trial seed above 2^63 - 1 ({seed} largest)")
    path = os.path.join(work, "rerun.json")
    with open(path, "w") as out:
        json.dump(config, out)
    command = [engine, "trial", "--config", path, "--seed", str(seed)]
    p = subprocess.run(command, capture_output=True, text=True, timeout=300)
    if not c.expect(p.returncode == 0, f"{' '.join(command)}: exit {p.returncode}\n{p.stderr}"):
        return
    got = json.loads(p.stdout)
    c.expect(got["seed"] == seed, f"trial --seed {seed} ran seed {got['seed']}")
    for key in ("reach", "path_efficiency"):
        values = [t[key] for t in got["tests"]]
        c.expect(values == want[key], f"rerun of {name} trial {k}: {key} {values}, the study "
                                      f"has {want[key]}")
    c.expect(got["macro"] == want["macro"],
             f"rerun of {name} trial {k}: {got['macro']} fields, the study has {want['macro']}")


def check_study(c, engine, work):
    full, partial, other = tiny_manifests(c.source)
    full_h5 = run_engine(engine, work, full)
    partial_h5 = run_engine(engine, work, partial, trials="0,2")
    other_h5 = run_engine(engine, work, other)
    names = [e["name"] for e in full["experiments"]]
    stems = expected_figures(names, {"fields": ["cart2", "ego3"], "movement": ["cart7", "ego7"]})
    check_plot(c, [full_h5], os.path.join(work, "plots_full"), stems, ["png", "pdf"])
    check_plot(c, [partial_h5], os.path.join(work, "plots_partial"),
               expected_figures(["cart7"], {}), ["png"],
               skipped=["fig7 receptive fields", "fig9_10 movement"])
    # An absent --trial: the per-trial figures are skipped, the others drawn.
    check_plot(c, [full_h5], os.path.join(work, "plots_trial9"), expected_figures(names, {}),
               ["png"], skipped=["fig7 receptive fields of cart2", "fig9_10 movement of cart7"],
               extra=["--trial", "9"])
    # Two files: the experiment name both have is labelled study/name (study_name in files).
    check_plot(c, [partial_h5, other_h5], os.path.join(work, "plots_both"),
               expected_figures(["analysis_partial_cart7", "analysis_other_cart7"], {}),
               ["png"], skipped=["fig7 receptive fields", "fig9_10 movement"])
    rc, _, stderr = c.script("plot.py", partial_h5, partial_h5, "--out",
                             os.path.join(work, "plots_twice"))
    c.expect(rc == 2 and "given twice" in stderr and partial_h5 in stderr,
             f"plot.py with the same file twice: exit {rc}, {stderr!r}")
    for path in (full_h5, partial_h5, other_h5):
        for fmt in ("markdown", "plain"):
            check_summary(c, path, fmt)
    # The variant without its trial 0: pairing by seed must match trials 1 and 2 to theirs.
    variant_h5 = run_engine(engine, work, variant_manifest(full), trials="1,2")
    check_compare(c, full_h5, variant_h5, other_h5)
    check_trial_rerun(c, engine, work, full_h5)
    check_events(c, engine, work)


# -- bad input --------------------------------------------------------------------------------

def check_bad_input(c, work):
    text = os.path.join(work, "notes.h5")
    with open(text, "w") as f:
        f.write("not an HDF5 file\n")
    foreign = os.path.join(work, "foreign.h5")
    with h5py.File(foreign, "w") as f:
        f["x"] = np.arange(3)
    trial = os.path.join(work, "trial-000.h5")
    with h5py.File(trial, "w") as f:
        f.attrs["format"] = "xcsf-arm trial"
    cases = [(os.path.join(work, "missing", "results.h5"), "no such file"),
             (work, "is a directory"), (text, "not an HDF5 file"),
             (foreign, "not an xcsf-arm results file"), (trial, "single trial")]
    for script in ("plot.py", "summary.py", "compare.py"):
        for path, why in cases:
            extra = {"plot.py": ["--out", os.path.join(work, "plots")],
                     "compare.py": [path]}.get(script, [])
            rc, stdout, stderr = c.script(script, path, *extra)
            c.expect(rc == 2 and path in stderr and why in stderr,
                     f"{script} {path}: exit {rc}, stderr {stderr!r} (expected exit 2 naming "
                     f"the path: {why})")
            c.expect(not stdout.strip(), f"{script} {path}: printed {stdout!r}")
    # An output directory that cannot be created, for a (hand-made, empty) results file.
    results = os.path.join(work, "results.h5")
    with h5py.File(results, "w") as f:
        f.attrs.update({"format": "xcsf-arm results", "schema_version": 1, "study": "x",
                        "trials": 1, "experiments": "[]", "complete": 1})
    # A results file without experiments has nothing to compare with anything.
    rc, stdout, stderr = c.script("compare.py", results, results)
    c.expect(rc == 2 and "no experiment name is in both files" in stderr and not stdout.strip(),
             f"compare.py of a file without experiments: exit {rc}, {stderr!r}")
    blocked = os.path.join(text, "plots")  # below a regular file
    rc, _, stderr = c.script("plot.py", results, "--out", blocked)
    c.expect(rc == 2 and blocked in stderr, f"plot.py --out {blocked}: exit {rc}, {stderr!r}")


def main():
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("case", choices=["study", "bad-input"])
    parser.add_argument("--engine", help="the xcsf-arm binary (case study)")
    parser.add_argument("--source", default=os.path.join(os.path.dirname(__file__), "..", ".."),
                        help="the repository root")
    args = parser.parse_args()
    c = Check(os.path.abspath(args.source))
    with tempfile.TemporaryDirectory(prefix="xcsfarm_analysis.") as work:
        if args.case == "study":
            if not args.engine or not os.access(args.engine, os.X_OK):
                print(f"FAIL: the engine {args.engine} is not an executable (build xcsf-arm)")
                return 1
            check_study(c, os.path.abspath(args.engine), work)
        else:
            check_bad_input(c, work)
    for f in c.failures:
        print("FAIL: " + f)
    if c.failures:
        print(f"{len(c.failures)} failure(s)")
        return 1
    print(f"OK: analysis {args.case}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
