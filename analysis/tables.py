"""Table formatting shared by summary.py and compare.py: rows of strings as Markdown or as plain
text with aligned columns, and the paper's "mean ± SD" of field counts."""

import numpy as np


def mean_sd(values):
    """Mean ± sample standard deviation (ddof = 1) to 2 decimals; "n/a" without values and for
    the SD of one value."""
    values = np.asarray([] if values is None else values, dtype=float)
    if values.size == 0:
        return "n/a"
    mean = f"{values.mean():.2f}"
    if values.size < 2:
        return f"{mean} ± n/a"
    return f"{mean} ± {values.std(ddof=1):.2f}"


def markdown(header, rows):
    lines = ["| " + " | ".join(header) + " |", "| " + " | ".join("---" for _ in header) + " |"]
    return "\n".join(lines + ["| " + " | ".join(r) + " |" for r in rows])


def plain(header, rows):
    widths = [max(len(r[k]) for r in [header] + rows) for k in range(len(header))]
    fmt = "  ".join("{:<%d}" % w for w in widths)
    lines = [fmt.format(*header), fmt.format(*("-" * w for w in widths))]
    return "\n".join(line.rstrip() for line in lines + [fmt.format(*r) for r in rows])
