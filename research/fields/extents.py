#!/usr/bin/python3
"""Fig. 8's "normalised extent" under two readings, per joint, pooled over the final populations
of every present trial of each experiment:

  box      the stored `extents`: the width of the rotated ellipsoid's bounding box along the joint,
           as a fraction of the joint's range, capped at 1 (what analysis/plot.py draws);
  stretch  twice the stretch (semi-axis) of dimension i before rotation, capped at 1: the
           genotype's extent, blind to the rotation.

    /usr/bin/python3 research/fields/extents.py results/fig5b/results.h5 [more.h5 ...]

Prints, per file and experiment, the fields pooled and each reading's median and first quartile
per joint (a Markdown table).
"""
import json
import sys

try:
    import h5py
    import numpy as np
except ImportError as missing:
    sys.exit(f"extents.py: {missing}; run it with /usr/bin/python3")


def pooled(e, column):
    rows = [g[column][()] for g in e["populations"].values() if g.attrs.get("fields", 0) > 0]
    return np.concatenate(rows) if rows else np.zeros((0, 0))


def main(paths):
    print("| file | experiment | fields | reading | " + " | ".join(f"q{j} median / Q1" for j in
                                                             range(1, 8)) + " |")
    print("| --- " * 11 + "|")
    for path in paths:
        with h5py.File(path, "r") as f:
            for name in json.loads(f.attrs["experiments"]):
                e = f["experiments"][name]
                box = pooled(e, "extents")
                if box.size == 0:
                    continue
                stretch = np.minimum(1.0, 2.0 * pooled(e, "stretches"))
                for reading, values in (("box", box), ("stretch", stretch)):
                    cells = [f"{np.median(values[:, j]):.2f} / {np.quantile(values[:, j], 0.25):.2f}"
                             for j in range(values.shape[1])]
                    print(f"| {f.attrs['study']} | {name} | {values.shape[0]} | {reading} | " +
                          " | ".join(cells) + " |")


if __name__ == "__main__":
    if len(sys.argv) < 2:
        sys.exit(__doc__)
    main(sys.argv[1:])
