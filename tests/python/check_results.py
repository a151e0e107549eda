#!/usr/bin/python3
"""Checks a study's results.h5 (layout: docs/RESULTS.md) with h5py and numpy.

Usage: /usr/bin/python3 tests/python/check_results.py RESULTS_H5 [--trials N]

Run it under /usr/bin/python3: the `python3` first on PATH is a separate interpreter without
h5py and numpy (Debian's python3-h5py and python3-numpy are installed for /usr/bin/python3).

For every experiment it checks the shapes (trials x tests, trials x curve points, 5 x tests),
that missing trials are NaN rows and present ones finite, that the stored quantiles equal
numpy.quantile(..., axis=0) (default 'linear' method, Hyndman-Fan type 7) over the present
trials to 1e-12, that every string attribute decodes as str, that the configurations and the
manifest parse as JSON, and that populations and movement traces have consistent shapes.
Exits 1 listing every mismatch, or prints one OK line.
"""

import argparse
import json
import sys

import h5py
import numpy as np

QUANTILES = [0.0, 0.25, 0.5, 0.75, 1.0]
TEST_SERIES = ["reach", "path_efficiency", "path_efficiency_all", "mean_steps"]
CURVE_SERIES = ["macro", "micro", "mean_error", "learning_share"]
ROOT_STRINGS = ["format", "study", "manifest", "engine_version", "experiments"]


class Checker:
    def __init__(self):
        self.problems = []

    def fail(self, where, what):
        self.problems.append(f"{where}: {what}")

    def expect(self, condition, where, what):
        if not condition:
            self.fail(where, what)
        return condition

    def string(self, obj, name):
        value = obj.attrs.get(name)
        where = f"{obj.name} attribute {name}"
        if self.expect(isinstance(value, str), where, f"is {type(value).__name__}, not str"):
            return value
        return None

    def json_attribute(self, obj, name):
        text = self.string(obj, name)
        if text is None:
            return None
        try:
            return json.loads(text)
        except json.JSONDecodeError as e:
            self.fail(f"{obj.name} attribute {name}", f"not JSON: {e}")
            return None

    def shape(self, dataset, want, dtype=None):
        if not self.expect(dataset.shape == tuple(want), dataset.name,
                           f"shape {dataset.shape}, expected {tuple(want)}"):
            return False
        if dtype is not None:
            return self.expect(dataset.dtype == np.dtype(dtype), dataset.name,
                               f"dtype {dataset.dtype}, expected {np.dtype(dtype)}")
        return True


def check_series(c, g, name, present, points):
    """A trials x points series: NaN rows exactly for missing trials."""
    d = g[name]
    if not c.shape(d, (len(present), points), "float64"):
        return None
    values = d[()]
    if points > 0:
        c.expect(np.isnan(values[~present]).all(), d.name, "a missing trial's row is not NaN")
        c.expect(np.isfinite(values[present]).all(), d.name, "a present trial has NaN or inf")
    return values


def check_quantiles(c, g, name, values, present):
    q = g[name + "_quantiles"]
    if not c.shape(q, (5, values.shape[1]), "float64"):
        return
    c.expect(q.attrs.get("rows") == "min,q1,median,q3,max", q.name,
             f"attribute rows is {q.attrs.get('rows')!r}")
    stored = q[()]
    if values.shape[1] == 0:
        return
    if not present.any():
        c.expect(np.isnan(stored).all(), q.name, "no trial is present but quantiles are not NaN")
        return
    want = np.quantile(values[present], QUANTILES, axis=0)
    # NaN where numpy gives NaN (a present trial's value is NaN: "never" in a recovery series).
    c.expect((np.isnan(stored) == np.isnan(want)).all(), q.name,
             "NaN where numpy.quantile is not, or the reverse")
    finite = ~np.isnan(want)
    error = np.max(np.abs(stored[finite] - want[finite]), initial=0.0)
    c.expect(error <= 1e-12, q.name, f"differs from numpy.quantile by {error:.3g}")


def check_population(c, p):
    if p.attrs.get("fields") == 0 and len(p) == 0:
        return  # a model without fields (the oracles): the attribute only
    n, m, k = p.attrs["condition_dim"], p.attrs["output_dim"], p.attrs["prediction_dim"]
    fields = p["centres"].shape[0]
    stated = p.attrs.get("fields")
    c.expect(stated == fields, p.name, f"attribute fields is {stated}, centres has {fields} rows")
    c.shape(p["centres"], (fields, n), "float64")
    c.shape(p["stretches"], (fields, n), "float64")
    c.shape(p["angles"], (fields, n * (n - 1) // 2), "float64")
    c.shape(p["shapes"], (fields, n, n), "float64")
    c.shape(p["jacobians"], (fields, m, k), "float64")
    c.expect(p["offsets"].shape[0] == fields, p["offsets"].name, "not one row per field")
    for name, dtype in [("numerosity", "int64"), ("experience", "int64"), ("fitness", "float64"),
                        ("error", "float64"), ("set_size", "float64")]:
        c.shape(p[name], (fields,), dtype)
    c.expect(p["extents"].shape[0] == fields, p["extents"].name, "not one row per field")
    if fields:
        extents = p["extents"][()]
        c.expect(((extents >= 0) & (extents <= 1)).all(), p["extents"].name, "outside [0, 1]")


def check_movement(c, t):
    steps = t["q"].shape[0]
    c.shape(t["cartesian"], (steps, 3), "float64")
    c.shape(t["egocentric"], (steps, 3), "float64")
    c.shape(t["distance"], (steps,), "float64")
    for name in ("switch_at", "reached_at"):
        c.expect(name in t.attrs, t.name, f"attribute {name} missing")


def check_recovery(c, g, present):
    """The recovery group against the per-trial reach series it summarises."""
    r = g["recovery"]
    at = r["at"][()]
    config = json.loads(g.attrs["config"])
    c.expect(list(at) == [e["at"] for e in config["events"]], r["at"].name, "differs from /events")
    iterations = g["test_iterations"][()]
    series = {"reach": g["reach"][()], "path_efficiency": g["path_efficiency"][()]}
    reach = series["reach"]
    window = max(config["test"]["after_event_span"], config["record_interval"])
    c.expect(r.attrs["window"] == window, r.name, f"window {r.attrs['window']}, want {window}")
    level = 5  # tests per level (docs/RESULTS.md)
    for k, event in enumerate(at):
        earlier = [a for a in at if a < event]
        later = [a for a in at if a > event]
        start = max(earlier) if earlier else 0
        until = min(later) if later else iterations[-1] + 1
        before = np.flatnonzero((iterations >= start) & (iterations < event))[-level:]
        after = np.flatnonzero((iterations >= event) & (iterations < until))
        for i in np.flatnonzero(present):
            want = {}
            for s, values in series.items():
                want[s + "_before"] = values[i, before].mean() if before.size else np.nan
                want[s + "_after"] = values[i, after[0]] if after.size else np.nan
            runs = [(iterations[j], reach[i, j:j + level].mean())
                    for n, j in enumerate(after) if n + level <= after.size]
            lows = [m for t, m in runs if t < event + window]
            want["reach_low"] = min(lows) if lows else np.nan
            back = [t - event for t, m in runs if m >= want["reach_before"] - 0.01 - 1e-12]
            want["recovery_iterations"] = back[0] if back else np.nan
            for name, value in want.items():
                got = r[name][i, k]
                same = np.isclose(got, value, rtol=1e-12, atol=0)
                c.expect(same or (np.isnan(got) and np.isnan(value)), r[name].name,
                         f"trial {i} event {k}: {got}, recomputed {value}")
    for name in r:
        if name != "at" and not name.endswith("_quantiles"):
            c.shape(r[name], (present.size, at.size), "float64")
            check_quantiles(c, r, name, r[name][()], present)


def check_experiment(c, g, trials):
    config = c.json_attribute(g, "config")
    c.expect(isinstance(config, dict), g.name, "attribute config is not a JSON object")
    c.string(g, "config_hash")
    c.shape(g["trial_seeds"], (trials,), "uint64")
    if not c.shape(g["present"], (trials,), "uint8"):
        return 0
    present = g["present"][()].astype(bool)
    tests = g["test_iterations"].shape[0]
    c.expect(g.attrs.get("test_points") == tests, g.name, "attribute test_points differs")
    c.shape(g["test_iterations"], (tests,), "int64")
    for name in TEST_SERIES:
        values = check_series(c, g, name, present, tests)
        if values is not None:
            check_quantiles(c, g, name, values, present)
    reach = g["reach"][()][present]
    c.expect(((reach >= 0) & (reach <= 1)).all(), g["reach"].name, "a share outside [0, 1]")
    points = g["curve_iterations"].shape[0]
    c.expect(g.attrs.get("curve_points") == points, g.name, "attribute curve_points differs")
    c.shape(g["curve_iterations"], (points,), "int64")
    for name in CURVE_SERIES:
        check_series(c, g, name, present, points)
    names = sorted(f"trial-{i:03d}" for i in np.flatnonzero(present))
    c.expect(sorted(g["populations"].keys()) == names, g["populations"].name,
             f"holds {sorted(g['populations'].keys())}, expected {names}")
    for name in g["populations"]:
        check_population(c, g["populations"][name])
    if "recovery" in g:
        check_recovery(c, g, present)
    for name in g.get("movement", {}):
        c.expect(name in names, g["movement"][name].name, "a trace of a missing trial")
        check_movement(c, g["movement"][name])
    return int(present.sum())


def check(path, trials_wanted):
    c = Checker()
    with h5py.File(path, "r") as f:
        if f.attrs.get("format") != "xcsf-arm results":
            print(f"{path}: not an xcsf-arm results file (root attribute format is "
                  f"{f.attrs.get('format')!r})", file=sys.stderr)
            return 1
        for name in ROOT_STRINGS:
            c.string(f, name)
        c.expect(f.attrs.get("schema_version") == 1, "/", "schema_version is not 1")
        c.json_attribute(f, "manifest")
        trials = int(f.attrs["trials"])
        if trials_wanted is not None:
            c.expect(trials == trials_wanted, "/", f"{trials} trials, expected {trials_wanted}")
        order = c.json_attribute(f, "experiments") or []
        c.expect(sorted(order) == sorted(f["experiments"].keys()), "/experiments",
                 f"members {sorted(f['experiments'].keys())} differ from attribute {order}")
        present = sum(check_experiment(c, f["experiments"][e], trials) for e in f["experiments"])
        expected = trials * len(f["experiments"])
        c.expect(int(f.attrs["complete"]) == int(present == expected), "/",
                 f"complete = {f.attrs['complete']} with {present} of {expected} trials present")
        for e in f["experiments"]:
            c.shape(f["timing"][e]["seconds"], (trials,), "float64")
        summary = (f"OK {path}: study {f.attrs['study']!r}, {len(f['experiments'])} experiments x "
                   f"{trials} trials, {present}/{expected} present, quantiles match numpy")
    if c.problems:
        print(f"{path}: {len(c.problems)} problem(s):", file=sys.stderr)
        for p in c.problems:
            print("  " + p, file=sys.stderr)
        return 1
    print(summary)
    return 0


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("results", help="a study's results.h5")
    parser.add_argument("--trials", type=int, help="the number of trials per experiment expected")
    args = parser.parse_args()
    try:
        return check(args.results, args.trials)
    except (OSError, KeyError) as e:
        print(f"{args.results}: cannot be checked: {e}", file=sys.stderr)
        return 1


if __name__ == "__main__":
    sys.exit(main())
