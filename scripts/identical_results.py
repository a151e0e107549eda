#!/usr/bin/python3
"""Whether two xcsf-arm HDF5 files (trial files or results.h5) hold the same results, bit for bit.

    /usr/bin/python3 scripts/identical_results.py A.h5 B.h5 [--ignore-attribute NAME ...]
                                                            [--ignore-path PATH ...]

Compares every dataset (type, shape and bytes; NaN equals NaN) and every attribute of every group
and dataset, except /timing (the wall-clock time) and what is named: --ignore-attribute config
--ignore-attribute config_hash --ignore-attribute engine_version compares two engines' files whose
resolved configurations differ only in form (an option added or retired). Objects present in one
file only are differences too. Prints each difference; exits 0 when there are none, 1 otherwise.
Run it with /usr/bin/python3 (Debian's h5py).
"""

import argparse
import sys

try:
    import h5py
    import numpy as np
except ImportError:
    print("identical_results.py needs h5py and numpy: run it with /usr/bin/python3")
    sys.exit(2)


def same_value(a, b):
    a, b = np.asarray(a), np.asarray(b)
    if a.dtype != b.dtype or a.shape != b.shape:
        return False
    return a.tobytes() == b.tobytes()


def walk(f, skip):
    """Every object's path and the object, depth first, without the skipped paths."""
    out = {"/": f}

    def visit(name, obj):
        path = "/" + name
        if not any(path == s or path.startswith(s + "/") for s in skip):
            out[path] = obj

    f.visititems(visit)
    return out


def compare(path_a, path_b, ignored_attributes, ignored_paths):
    differences = []
    skip = ["/timing"] + list(ignored_paths)
    with h5py.File(path_a, "r") as fa, h5py.File(path_b, "r") as fb:
        a, b = walk(fa, skip), walk(fb, skip)
        for path in sorted(set(a) | set(b)):
            if path not in a or path not in b:
                differences.append(f"{path}: only in {path_a if path in a else path_b}")
                continue
            x, y = a[path], b[path]
            if isinstance(x, h5py.Dataset) != isinstance(y, h5py.Dataset):
                differences.append(f"{path}: a dataset in one file, a group in the other")
                continue
            if isinstance(x, h5py.Dataset) and not same_value(x[()], y[()]):
                differences.append(f"{path}: the data differ")
            for name in sorted(set(x.attrs) | set(y.attrs)):
                if name in ignored_attributes:
                    continue
                if name not in x.attrs or name not in y.attrs:
                    differences.append(f"{path} attribute {name}: only in one file")
                elif not same_value(x.attrs[name], y.attrs[name]):
                    differences.append(f"{path} attribute {name}: differs")
    return differences


def main():
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("a")
    parser.add_argument("b")
    parser.add_argument("--ignore-attribute", action="append", default=[])
    parser.add_argument("--ignore-path", action="append", default=[])
    args = parser.parse_args()
    differences = compare(args.a, args.b, set(args.ignore_attribute), args.ignore_path)
    for d in differences:
        print(d)
    print("identical" if not differences else f"{len(differences)} difference(s)")
    return 0 if not differences else 1


if __name__ == "__main__":
    sys.exit(main())
