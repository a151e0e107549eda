"""Reading a study's results.h5 (layout: docs/RESULTS.md) for plot.py, summary.py and compare.py.

Run the scripts under /usr/bin/python3: the `python3` first on PATH may be a separate interpreter
without Debian's python3-h5py and python3-numpy.

open_results() checks that a path is an xcsf-arm results file and raises InputError (the scripts
exit 2) naming the path otherwise; load() opens one or more files and gives one Experiment per
experiment, in manifest order, each with its resolved configuration, the present trials and
accessors for the series, the final populations and the single movements.
"""

import json
import os

import h5py
import numpy as np

EXIT_BAD_INPUT = 2
RESULTS_FORMAT = "xcsf-arm results"
SCHEMA_VERSION = 1
QUANTILES = (0.0, 0.25, 0.5, 0.75, 1.0)


class InputError(Exception):
    """Bad input (a missing, unreadable or foreign file): the scripts exit 2 with the message."""


def open_results(path):
    """Opens `path` read-only as an xcsf-arm results.h5, or raises InputError naming it."""
    if not os.path.exists(path):
        raise InputError(f"{path}: no such file")
    if os.path.isdir(path):
        hint = os.path.join(path, "results.h5")
        raise InputError(f"{path}: is a directory (the study's results are in {hint})")
    try:
        if not h5py.is_hdf5(path):
            raise InputError(f"{path}: not an HDF5 file")
        f = h5py.File(path, "r")
    except OSError as e:
        raise InputError(f"{path}: cannot be read as HDF5 ({e})") from e
    fmt = f.attrs.get("format")
    if fmt != RESULTS_FORMAT:
        f.close()
        if fmt == "xcsf-arm trial":
            raise InputError(f"{path}: is a single trial's file, not a study's results.h5 "
                             "(`xcsf-arm merge DIR` writes DIR/results.h5)")
        raise InputError(f"{path}: not an xcsf-arm results file (format attribute {fmt!r}, "
                         f"expected {RESULTS_FORMAT!r})")
    version = f.attrs.get("schema_version")
    if version != SCHEMA_VERSION:
        f.close()
        raise InputError(f"{path}: schema_version {version}, this script reads "
                         f"{SCHEMA_VERSION}")
    return f


def trial_name(trial):
    """The group name of a trial index: trial-000."""
    return f"trial-{trial:03d}"


class Experiment:
    """One experiment of a results file: /experiments/<name> and its resolved configuration."""

    def __init__(self, f, name, label):
        self.file = f
        self.name = name
        self.label = label  # the name shown in figures, tables and file names
        self.study = f.attrs["study"]
        self.group = f["experiments"][name]
        self.config = json.loads(self.group.attrs["config"])
        self.trials = int(f.attrs["trials"])
        self.present = self.group["present"][()].astype(bool)

    # -- configuration -------------------------------------------------------------------------

    @property
    def task_space(self):
        return self.config["task_space"]

    @property
    def learner(self):
        return self.config["learner"]

    @property
    def population_bound(self):
        return self.config["xcsf"]["max_population"]

    def active_joints(self):
        """[(name, min, max)] of the arm's active joints, in order (rad)."""
        return [(j["name"], j["min"], j["max"])
                for j in self.config["arm"]["joints"] if j.get("active", True)]

    def condensation_iteration(self):
        """The iteration at which condensation starts, or None when it never does."""
        if self.learner != "xcsf":
            return None
        start = self.config["xcsf"]["condensation_start"]
        return None if start >= 1.0 else start * self.config["iterations"]

    def describe(self):
        """A short line of the settings: task space, arm, N (or the learner)."""
        parts = [self.task_space, self.config["arm"]["name"]]
        if self.learner == "xcsf":
            parts.append(f"N = {self.population_bound:,}")
        else:
            parts.append(self.learner)
        return ", ".join(parts)

    # -- trials and series ---------------------------------------------------------------------

    def present_count(self):
        return int(self.present.sum())

    def present_trials(self):
        return [int(t) for t in np.flatnonzero(self.present)]

    def test_iterations(self):
        return self.group["test_iterations"][()]

    def curve_iterations(self):
        return self.group["curve_iterations"][()]

    def series(self, name):
        """The present trials' rows of a trials x points series (trials in index order)."""
        return self.group[name][()][self.present]

    def stored_quantiles(self, name):
        """The stored 5 x T quantiles of a test series (rows min, q1, median, q3, max)."""
        return self.group[name + "_quantiles"][()]

    def curve_quantiles(self, name):
        """5 x P quantiles over the present trials of a learning-curve series (the file stores
        none); numpy's default method, as the stored test-series quantiles."""
        values = self.series(name)
        if values.shape[0] == 0:
            return np.full((len(QUANTILES), values.shape[1]), np.nan)
        return np.quantile(values, QUANTILES, axis=0)

    def has_tests(self):
        return self.present_count() > 0 and self.test_iterations().size > 0

    def has_curve(self):
        return self.present_count() > 0 and self.curve_iterations().size > 0

    # -- populations and movements -------------------------------------------------------------

    def population(self, trial):
        """The final population group of a trial, or None when absent."""
        pops = self.group.get("populations")
        if pops is None:
            return None
        return pops.get(trial_name(trial))

    def populated_trials(self):
        """Present trials whose final population holds at least one receptive field."""
        out = []
        for t in self.present_trials():
            p = self.population(t)
            if p is not None and int(p.attrs["fields"]) > 0:
                out.append(t)
        return out

    def movement(self, trial):
        """The single-movement group of a trial, or None when absent."""
        moves = self.group.get("movement")
        if moves is None:
            return None
        return moves.get(trial_name(trial))

    def moved_trials(self):
        return [t for t in self.present_trials() if self.movement(t) is not None]

    def final_fields(self):
        """Receptive fields (macro-classifiers) of each present trial's final population."""
        macro = self.series("macro")
        return macro[:, -1] if macro.shape[1] > 0 else np.array([])


def load(paths):
    """Opens every path (InputError on the first bad one) and returns (files, experiments).
    With several files, experiment names that occur in more than one are labelled study/name."""
    files = [open_results(p) for p in paths]
    per_file = [json.loads(f.attrs["experiments"]) for f in files]
    seen = {}
    for names in per_file:
        for n in names:
            seen[n] = seen.get(n, 0) + 1
    exps = []
    for f, names in zip(files, per_file):
        for n in names:
            label = f"{f.attrs['study']}/{n}" if seen[n] > 1 else n
            if any(e.label == label for e in exps):
                raise InputError(f"{f.filename}: experiment {label} is given twice")
            exps.append(Experiment(f, n, label))
    return files, exps
