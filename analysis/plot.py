#!/usr/bin/python3
"""Draws the figures of Stalph & Butz (2012) that a study's results.h5 has data for.

    /usr/bin/python3 analysis/plot.py RESULTS.h5 [RESULTS.h5 ...] [--out DIR] [--pdf]
                                      [--trial K] [--field-scale S] [--dpi D]

Figures (file names under DIR; <exp> is the experiment's name):
  fig4_learning_curve_<exp>.png  Fig. 4: macro and micro population size (left axis) and mean
                                 absolute prediction error (right axis) against iterations, both
                                 log-scaled; median and quartile band over the present trials.
  fig5_6_offline_performance.png Figs. 5, 6: reach share and path efficiency of the offline tests
                                 against iterations, median and quartile band, one panel per
                                 experiment.
  fig7_receptive_fields_<exp>.png
                                 Fig. 7: the final receptive fields of one trial of a 2-DoF arm
                                 as ellipses in the normalised (q1, q4) plane, of a 3-DoF arm as
                                 3-D wireframe ellipsoids and their three projections; drawn at
                                 20 % of their size (--field-scale).
  fig8_extents.png               Fig. 8: box plots of the receptive fields' extents per joint,
                                 pooled over the present trials' final populations, one panel per
                                 experiment (Cartesian and egocentric side by side): each field's
                                 bounding-box width along the joint (the stored extents).
  fig8_extents_stretch.png       the same for the other reading of "normalised extent": twice the
                                 field's stretch (semi-axis) of dimension i before rotation,
                                 capped at 1.
  fig9_10_movement_<exp>.png     Figs. 9, 10: the single movement of one trial: joint angles and
                                 the Cartesian end effector against time, the switch of the
                                 secondary task marked.
  body_changes_<study>.png       with body changes (`events`): the reach of every experiment of
                                 the study overlaid (median and quartile band; the baselines
                                 oracle, stale oracle and learning from scratch among them), each
                                 event marked; left the whole run, right the 40,000 iterations
                                 around the first event.
Figures a file has no data for are skipped with a message on stderr; the paths written go to
stdout, one a line. With several files, experiments of the same name are labelled study/name.
Exit codes: 0 done, 2 bad input (a missing or unreadable file, nothing drawn).

Run it with /usr/bin/python3 (Debian's python3-numpy, python3-h5py and python3-matplotlib).
"""

import argparse
import math
import os
import re
import sys

try:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    import numpy as np
    from matplotlib.collections import PolyCollection
    from mpl_toolkits.mplot3d.art3d import Line3DCollection

    from results_file import EXIT_BAD_INPUT, InputError, load
except ImportError as missing:
    sys.exit(f"plot.py: {missing}; run it with /usr/bin/python3 (apt-get install "
             "python3-numpy python3-h5py python3-matplotlib)")

PAPER_FIELD_SCALE = 0.2  # Fig. 7: "All RFs are depicted at 20% of their actual size"
ELLIPSE_POINTS = 60
WIRE_MERIDIANS, WIRE_PARALLELS = 8, 5


# -- small helpers ---------------------------------------------------------------------------

def events_text(exp):
    """An experiment's body changes, "AT: change; ..." ("" without any)."""
    return "; ".join(f"{e['at']}: " + ", ".join(f"{k} {v}" for k, v in e["change"].items())
                     for e in exp.config.get("events", []))


def safe_name(label):
    """A label as a file-name part (study/name -> study_name)."""
    return re.sub(r"[^A-Za-z0-9._-]", "_", label)


def band(ax, x, quantiles, colour, label):
    """The median as a line and the first to third quartile as a shaded band."""
    ax.fill_between(x, quantiles[1], quantiles[3], color=colour, alpha=0.25, linewidth=0)
    return ax.plot(x, quantiles[2], color=colour, label=label)[0]


def positive(values):
    """Values for a log axis: non-positive entries become NaN (not drawn)."""
    v = np.asarray(values, dtype=float).copy()
    v[~(v > 0)] = np.nan
    return v


def grid(count, columns=2, width=6.0, height=3.8, **kwargs):
    """A figure with `count` panels in rows of `columns`; unused panels are removed."""
    ncols = min(count, columns)
    nrows = math.ceil(count / ncols)
    fig, axes = plt.subplots(nrows, ncols, figsize=(width * ncols, height * nrows),
                             squeeze=False, layout="constrained", **kwargs)
    flat = list(axes.flat)
    for ax in flat[count:]:
        ax.remove()
    return fig, flat[:count]


def error_unit(exp):
    if exp.task_space == "cartesian":
        return "m per step"
    return "task units per step (d in m, rho and psi in rad)"


def trials_text(exp, used=None):
    n = exp.present_count() if used is None else used
    return f"{n} of {exp.trials} trial{'s' if exp.trials != 1 else ''}"


# -- the shapes of receptive fields -------------------------------------------------------------

def axes_of(shape):
    """Semi-axes of the ellipsoid x^T D x < 1 as the columns of a matrix (normalised units)."""
    w, v = np.linalg.eigh(shape)
    return v / np.sqrt(np.maximum(w, 1e-300))


def ellipse_outline(centre, shape, scale):
    """ELLIPSE_POINTS x 2 points of the ellipse (x - c)^T D (x - c) = 1 shrunk by `scale`."""
    t = np.linspace(0.0, 2.0 * np.pi, ELLIPSE_POINTS)
    unit = np.vstack([np.cos(t), np.sin(t)])
    return (centre[:, None] + scale * axes_of(shape) @ unit).T


def projected_shape(shape, i, j):
    """The shape matrix of the ellipsoid's shadow on the (i, j) plane: the inverse of the
    (i, j) block of D^-1."""
    cov = np.linalg.inv(shape)
    return np.linalg.inv(cov[np.ix_([i, j], [i, j])])


def ellipsoid_wires(centre, shape, scale):
    """Meridians and parallels of a 3-D ellipsoid, each an M x 3 polyline."""
    m = scale * axes_of(shape)
    lines = []
    phi = np.linspace(0.0, np.pi, 20)
    for theta in np.linspace(0.0, np.pi, WIRE_MERIDIANS, endpoint=False):
        half = np.vstack([np.cos(theta) * np.sin(phi), np.sin(theta) * np.sin(phi), np.cos(phi)])
        other = half[:, ::-1] * np.array([[-1.0], [-1.0], [1.0]])  # azimuth + pi, bottom to top
        lines.append((centre[:, None] + m @ np.hstack([half, other])).T)
    theta = np.linspace(0.0, 2.0 * np.pi, 30)
    for phi in np.linspace(0.0, np.pi, WIRE_PARALLELS + 2)[1:-1]:
        u = np.vstack([np.cos(theta) * np.sin(phi), np.sin(theta) * np.sin(phi),
                       np.full_like(theta, np.cos(phi))])
        lines.append((centre[:, None] + m @ u).T)
    return lines


def joint_label(joint):
    name, lo, hi = joint
    return f"{name}, normalised (0: {lo:g} rad, 1: {hi:g} rad)"


def draw_ellipses(ax, centres, shapes, scale, joints, i, j):
    polygons = [ellipse_outline(c[[i, j]], projected_shape(d, i, j) if len(c) > 2 else d, scale)
                for c, d in zip(centres, shapes)]
    ax.add_collection(PolyCollection(polygons, facecolors=(0.12, 0.35, 0.65, 0.12),
                                     edgecolors=(0.05, 0.2, 0.45, 0.8), linewidths=0.6))
    ax.set_xlim(0, 1)
    ax.set_ylim(0, 1)
    ax.set_aspect("equal")
    ax.set_xlabel(joint_label(joints[i]))
    ax.set_ylabel(joint_label(joints[j]))


# -- the figures -------------------------------------------------------------------------------

class Drawer:
    """Draws the figures into one directory and remembers what it wrote and skipped."""

    def __init__(self, out, formats, dpi, trial, field_scale):
        self.out = out
        self.formats = formats
        self.dpi = dpi
        self.trial = trial
        self.field_scale = field_scale
        self.written = []
        self.skipped = []

    def save(self, fig, stem):
        for ext in self.formats:
            path = os.path.join(self.out, f"{stem}.{ext}")
            fig.savefig(path, dpi=self.dpi)
            self.written.append(path)
            print(path, flush=True)
        plt.close(fig)

    def skip(self, what, why):
        self.skipped.append(f"{what}: {why}")
        print(f"plot.py: skipped {what}: {why}", file=sys.stderr, flush=True)

    def pick_trial(self, exp, candidates, what):
        """The trial to draw: --trial when given (and available), else the first candidate."""
        if not candidates:
            return None
        if self.trial is None:
            return candidates[0]
        if self.trial in candidates:
            return self.trial
        self.skip(what, f"trial {self.trial} has no data (available: "
                        f"{', '.join(map(str, candidates))})")
        return None

    # Fig. 4 ----------------------------------------------------------------------------------

    def learning_curves(self, exps):
        drawn = [e for e in exps if e.has_curve()]
        if not drawn:
            self.skip("fig4 learning curve", "no experiment has a learning curve (no trial "
                      "present, or no curve points)")
        for exp in drawn:
            self.learning_curve(exp)

    def learning_curve(self, exp):
        x = exp.curve_iterations()
        fig, ax = plt.subplots(figsize=(7.0, 4.2), layout="constrained")
        handles = []
        for name, colour, label in (("micro", "C0", "micro (numerosity sum)"),
                                    ("macro", "C1", "macro (receptive fields)")):
            q = np.array([positive(row) for row in exp.curve_quantiles(name)])
            handles.append(band(ax, x, q, colour, label))
        ax.set_yscale("log")
        ax.set_xlabel("learning iterations")
        ax.set_ylabel("population size")
        right = ax.twinx()
        q = np.array([positive(row) for row in exp.curve_quantiles("mean_error")])
        handles.append(band(right, x, q, "C3", "mean absolute error"))
        right.set_yscale("log")
        right.set_ylabel(f"mean absolute error ({error_unit(exp)})")
        condensation = exp.condensation_iteration()
        if condensation is not None:
            handles.append(ax.axvline(condensation, color="0.4", linestyle=":",
                                      label="condensation starts"))
        ax.set_xlim(0, x[-1])
        ax.legend(handles=handles, loc="lower left", fontsize="small")
        ax.set_title(f"Learning curve: {exp.label} ({exp.describe()})\n"
                     f"median and quartiles over {trials_text(exp)}", fontsize="medium")
        self.save(fig, f"fig4_learning_curve_{safe_name(exp.label)}")

    # Figs. 5, 6 ------------------------------------------------------------------------------

    def offline_performance(self, exps):
        drawn = [e for e in exps if e.has_tests()]
        if not drawn:
            self.skip("fig5_6 offline performance", "no experiment has offline test points")
            return
        fig, axes = grid(len(drawn), sharey=True)
        for ax, exp in zip(axes, drawn):
            x = exp.test_iterations()
            band(ax, x, exp.stored_quantiles("reach"), "C0", "reached goals")
            band(ax, x, exp.stored_quantiles("path_efficiency"), "C2", "path efficiency")
            ax.set_ylim(0, 1.02)
            ax.set_xlim(0, x[-1])
            ax.set_xlabel("learning iterations")
            ax.set_ylabel("share / efficiency")
            ax.grid(alpha=0.3)
            ax.set_title(f"{exp.label} ({exp.describe()})\n{trials_text(exp)}, "
                         f"{exp.config['test']['tasks']} tasks per test", fontsize="medium")
            ax.legend(loc="lower right", fontsize="small")
        fig.suptitle("Offline performance: median and quartiles over trials", fontsize="medium")
        self.save(fig, "fig5_6_offline_performance")

    # Body changes -----------------------------------------------------------------------------

    def body_changes(self, exps):
        studies = {}
        for exp in exps:
            studies.setdefault(exp.group.file.attrs["study"], []).append(exp)
        for study, members in studies.items():
            events = sorted({e["at"] for exp in members for e in exp.config.get("events", [])})
            drawn = [e for e in members if e.has_tests()]
            if not events or not drawn:
                continue
            # One list of events for all: in the title; different ones: each in its legend entry.
            changes = {exp.label: events_text(exp) for exp in drawn}
            shared = len(set(changes.values())) == 1
            fig, (whole, near) = plt.subplots(1, 2, figsize=(12.0, 4.2), layout="constrained")
            for i, exp in enumerate(drawn):
                label = f"{exp.label} ({trials_text(exp)})"
                if not shared:
                    label += f": {changes[exp.label] or 'no change'}"
                for ax in (whole, near):
                    band(ax, exp.test_iterations(), exp.stored_quantiles("reach"), f"C{i}",
                         label if ax is whole else None)
            for ax in (whole, near):
                for at in events:
                    ax.axvline(at, color="0.3", linestyle="--", linewidth=1)
                ax.set_xlabel("learning iterations")
                ax.set_ylabel("reach share")
                ax.grid(alpha=0.3)
            last = max(exp.test_iterations()[-1] for exp in drawn)
            whole.set_xlim(0, last)
            near.set_xlim(max(0, events[0] - 20000), min(last, events[0] + 20000))
            whole.set_title(f"{study}: reach, median and quartiles (events dashed)",
                            fontsize="medium")
            near.set_title("around the first event"
                           + (f" ({changes[drawn[0].label]})" if shared else ""),
                           fontsize="small")
            whole.legend(loc="best", fontsize="small")
            for ax in (whole, near):
                ax.set_ylim(0, 1.02)
            self.save(fig, f"body_changes_{safe_name(study)}")

    # Fig. 7 ----------------------------------------------------------------------------------

    def receptive_fields(self, exps):
        drawn = 0
        other = []
        for exp in exps:
            trials = exp.populated_trials()
            n = len(exp.active_joints())
            if not trials:
                continue
            if n not in (2, 3):
                other.append(f"{exp.label} ({n} joints)")
                continue
            trial = self.pick_trial(exp, trials, f"fig7 receptive fields of {exp.label}")
            if trial is not None:
                self.receptive_field_figure(exp, trial)
                drawn += 1
        if drawn == 0 and not self.skipped_for("fig7"):
            why = "no final population of a 2- or 3-DoF arm"
            if other:
                why += " (drawn only for 2 and 3 active joints; " + ", ".join(other) + ")"
            self.skip("fig7 receptive fields", why)

    def skipped_for(self, prefix):
        return any(s.startswith(prefix) for s in self.skipped)

    def receptive_field_figure(self, exp, trial):
        pop = exp.population(trial)
        centres, shapes = pop["centres"][()], pop["shapes"][()]
        joints = exp.active_joints()
        scale = self.field_scale
        title = (f"Receptive fields: {exp.label} ({exp.describe()})\n"
                 f"trial {trial}, {len(centres)} fields at {scale:.0%} of their size")
        if len(joints) == 2:
            fig, ax = plt.subplots(figsize=(5.5, 5.5), layout="constrained")
            draw_ellipses(ax, centres, shapes, scale, joints, 0, 1)
            ax.set_title(title, fontsize="small")
        else:
            fig = plt.figure(figsize=(11, 10), layout="constrained")
            ax3 = fig.add_subplot(2, 2, 1, projection="3d")
            wires = [w for c, d in zip(centres, shapes) for w in ellipsoid_wires(c, d, scale)]
            ax3.add_collection3d(Line3DCollection(wires, colors=[(0.05, 0.2, 0.45, 0.35)],
                                                  linewidths=0.25))
            ax3.set_xlim(0, 1)
            ax3.set_ylim(0, 1)
            ax3.set_zlim(0, 1)
            ax3.set_box_aspect((1, 1, 1))
            for setter, joint in zip((ax3.set_xlabel, ax3.set_ylabel, ax3.set_zlabel), joints):
                setter(f"{joint[0]} (normalised)")
            for k, (i, j) in enumerate(((0, 1), (0, 2), (1, 2))):
                draw_ellipses(fig.add_subplot(2, 2, k + 2), centres, shapes, scale, joints, i, j)
            fig.suptitle(title + "\n(top left: ellipsoids; others: their projections)",
                         fontsize="medium")
        self.save(fig, f"fig7_receptive_fields_{safe_name(exp.label)}")

    # Fig. 8 ----------------------------------------------------------------------------------

    def extents(self, exps):
        drawn = [(e, e.populated_trials()) for e in exps]
        drawn = [(e, t) for e, t in drawn if t]
        if not drawn:
            self.skip("fig8 extents", "no final population with receptive fields (the oracle "
                      "has none)")
            return
        # The two readings of the paper's "normalised extent": the rotated field's bounding box
        # (the stored extents), and the genotype's 2 x stretch before rotation, capped at 1.
        readings = (
            ("fig8_extents", "bounding-box width", lambda p: p["extents"][()]),
            ("fig8_extents_stretch", "2 x stretch before rotation",
             lambda p: np.minimum(1.0, 2.0 * p["stretches"][()])),
        )
        for stem, what, values in readings:
            self.extent_figure(drawn, stem, what, values)

    def extent_figure(self, drawn, stem, what, values):
        fig, axes = grid(len(drawn), width=6.4, height=4.2, sharey=True)
        for ax, (exp, trials) in zip(axes, drawn):
            data = np.vstack([values(exp.population(t)) for t in trials])
            names = [j[0] for j in exp.active_joints()]
            ax.boxplot([data[:, k] for k in range(data.shape[1])], labels=names, whis=1.5,
                       flierprops={"marker": "x", "markersize": 4, "alpha": 0.5},
                       medianprops={"linewidth": 2.2, "color": "black"})
            ax.set_ylim(0, 1.05)
            ax.set_ylabel("normalised extent")
            ax.grid(axis="y", alpha=0.3)
            ax.set_title(f"{exp.label} ({exp.describe()})\n{len(data)} fields of "
                         f"{trials_text(exp, len(trials))}", fontsize="medium")
        fig.suptitle(f"Receptive-field extents per joint (final populations): {what}",
                     fontsize="medium")
        self.save(fig, stem)

    # Figs. 9, 10 -----------------------------------------------------------------------------

    def movements(self, exps):
        drawn = 0
        for exp in exps:
            trials = exp.moved_trials()
            if not trials:
                continue
            trial = self.pick_trial(exp, trials, f"fig9_10 movement of {exp.label}")
            if trial is not None:
                self.movement(exp, trial)
                drawn += 1
        if drawn == 0 and not self.skipped_for("fig9_10"):
            self.skip("fig9_10 movement", "no experiment records the single movement "
                      "(movement.enabled)")

    def movement(self, exp, trial):
        m = exp.movement(trial)
        q, cart = m["q"][()], m["cartesian"][()]
        switch_at, reached_at = int(m.attrs["switch_at"]), int(m.attrs["reached_at"])
        settings = exp.config["movement"]
        t = np.arange(len(q))
        fig, (ax_q, ax_x) = plt.subplots(1, 2, figsize=(13, 4.6), layout="constrained")
        names = [j[0] for j in exp.active_joints()]
        for k, name in enumerate(names):
            line = ax_q.plot(t, q[:, k], label=name, linewidth=1.2)[0]
            if name == settings["joint"] and switch_at < len(t):
                ax_q.hlines(settings["angle"], switch_at, t[-1], colors=line.get_color(),
                            linestyles=":", linewidth=1)
        ax_q.set_ylabel("joint angle (rad)")
        goal = settings["goal"]
        for k, axis in enumerate("xyz"):
            line = ax_x.plot(t, cart[:, k], label=axis, linewidth=1.2)[0]
            ax_x.axhline(goal[k], color=line.get_color(), linestyle=":", linewidth=1)
        ax_x.set_ylabel("end effector, Cartesian (m); dotted: the goal")
        for ax in (ax_q, ax_x):
            ax.axvline(switch_at, color="0.3", linestyle="--", linewidth=1,
                       label=f"switch: prefer {settings['joint']} = {settings['angle']:g}")
            if reached_at >= 0:
                ax.axvline(reached_at, color="0.5", linestyle="-.", linewidth=1,
                           label=f"reached at t = {reached_at}")
            ax.set_xlabel("time step")
            ax.set_xlim(0, t[-1])
            ax.grid(alpha=0.3)
            ax.legend(fontsize="small", loc="best", ncol=2)
        reached = f"reached at t = {reached_at}" if reached_at >= 0 else "goal not reached"
        fig.suptitle(f"Single movement: {exp.label} ({exp.describe()}), trial {trial} after "
                     f"{exp.config['iterations']:,} iterations; {reached}, final distance "
                     f"{m['distance'][-1]:.3f} m", fontsize="medium")
        ax_q.set_title("a  joint angles", loc="left", fontsize="medium")
        ax_x.set_title("b  Cartesian end effector location", loc="left", fontsize="medium")
        self.save(fig, f"fig9_10_movement_{safe_name(exp.label)}")


def parse_args(argv):
    parser = argparse.ArgumentParser(
        description="Draws the paper's figures (Stalph & Butz 2012, Figs. 4-10) that a study's "
                    "results.h5 has data for; prints the paths it wrote.")
    parser.add_argument("results", nargs="+", metavar="RESULTS.h5",
                        help="a study's results.h5 (several: their experiments are combined, "
                             "e.g. fig4_5 and fig6 for the extents side by side)")
    parser.add_argument("--out", metavar="DIR",
                        help="where to write (default: plots/ beside the first file)")
    parser.add_argument("--pdf", action="store_true", help="also write every figure as PDF")
    parser.add_argument("--trial", type=int, metavar="K",
                        help="the trial drawn in the per-trial figures (receptive fields, single "
                             "movement; default: the first present one)")
    parser.add_argument("--field-scale", type=float, default=PAPER_FIELD_SCALE, metavar="S",
                        help="size at which receptive fields are drawn (default 0.2, the paper's)")
    parser.add_argument("--dpi", type=int, default=150, help="PNG resolution (default 150)")
    args = parser.parse_args(argv)
    if args.field_scale <= 0:
        parser.error("--field-scale must be positive")
    if args.dpi <= 0:
        parser.error("--dpi must be positive")
    return args


def main(argv=None):
    args = parse_args(argv)
    try:
        files, exps = load(args.results)
    except InputError as e:
        print(f"plot.py: {e}", file=sys.stderr)
        return EXIT_BAD_INPUT
    out = args.out or os.path.join(os.path.dirname(os.path.abspath(args.results[0])), "plots")
    try:
        os.makedirs(out, exist_ok=True)
    except OSError as e:
        print(f"plot.py: {out}: cannot create the output directory ({e.strerror})",
              file=sys.stderr)
        return EXIT_BAD_INPUT
    formats = ["png", "pdf"] if args.pdf else ["png"]
    drawer = Drawer(out, formats, args.dpi, args.trial, args.field_scale)
    drawer.learning_curves(exps)
    drawer.offline_performance(exps)
    drawer.body_changes(exps)
    drawer.receptive_fields(exps)
    drawer.extents(exps)
    drawer.movements(exps)
    for f in files:
        f.close()
    if not drawer.written:
        print("plot.py: nothing to draw", file=sys.stderr)
    return 0


if __name__ == "__main__":
    sys.exit(main())
