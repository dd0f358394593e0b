#!/usr/bin/python3
"""Error plots of `hyperfit run` logs (errors.png) and of two runs overlaid (compare --plot).

    plot_log.py LOG.csv [--summary summary.json] [--title T] --out errors.png
    plot_log.py A.csv B.csv --out compare.png          (two runs: A solid, B dashed)

Reads both log formats: a static scenario's (time,tip_error,tip_goal_error,junction<j>_error,
...,shape_rms,shape_max,...) and a moving one's (time,solve_seconds,...,kin_tip_error,
kin_shape_rms,...,tip_error,shape_rms,shape_max,junction<j>_error,target_*,qpos_*,force_*).
The error axis is logarithmic (a tick at every decade), errors in the model's length units.
With a summary (by default summary.json beside a single log) it marks the end of the move,
each tip move and the settling tolerance. The PNG carries no timestamp or version: the same
log gives the same bytes. Exit status 3 (one line on stderr) if matplotlib is missing, 2 for
unreadable input.
"""

import argparse
import csv
import json
import math
import os
import sys

# errors below this are round-off: the axis stops here
FLOOR = 1e-13

# column -> (label, colour, line width, line style) for the errors worth plotting, in drawing order
STATIC_SERIES = [
    ("shape_rms", "shape RMS (link ends vs curve)", "#1f4fbf", 1.8, "-"),
    ("shape_max", "shape max (link ends vs curve)", "#7f9fdf", 1.2, "-"),
    ("tip_goal_error", "tip vs goal", "#e08000", 1.6, "-"),
    ("tip_error", "tip vs kinematic solution", "#c81010", 1.8, "-"),
]
MOVING_SERIES = [
    ("kin_shape_rms", "kinematic shape RMS (vs curve)", "#10a0a0", 1.5, "--"),
    ("kin_tip_error", "kinematic tip vs its end", "#e08000", 1.5, "--"),
    ("shape_rms", "simulated shape RMS (vs curve)", "#1f4fbf", 1.8, "-"),
    ("shape_max", "simulated shape max (vs curve)", "#7f9fdf", 1.2, "-"),
    ("tip_error", "simulated tip vs kinematic tip", "#c81010", 1.8, "-"),
]
JUNCTION_COLOURS = ["#2ca02c", "#9467bd", "#8c564b", "#e377c2", "#17becf", "#bcbd22", "#7f7f7f"]


class InputError(Exception):
    pass


def read_log(path):
    """The log as {column: [floats]} plus the column order."""
    try:
        with open(path, newline="") as f:
            rows = list(csv.reader(f))
    except OSError as e:
        raise InputError(f"{path}: cannot read: {e.strerror}")
    rows = [r for r in rows if r and any(c.strip() for c in r)]
    if not rows:
        raise InputError(f"{path}: empty file (expected a CSV header)")
    header = [c.strip() for c in rows[0]]
    if "time" not in header:
        raise InputError(f"{path}: no time column")
    cols = {c: [] for c in header}
    for n, r in enumerate(rows[1:], start=2):
        if len(r) != len(header):
            raise InputError(f"{path}:{n}: {len(r)} values for {len(header)} columns")
        for c, v in zip(header, r):
            try:
                cols[c].append(float(v))
            except ValueError:
                raise InputError(f"{path}:{n}: {c}: not a number: '{v.strip()}'")
    return header, cols


def read_summary(path):
    try:
        with open(path) as f:
            return json.load(f)
    except OSError as e:
        raise InputError(f"{path}: cannot read: {e.strerror}")
    except ValueError as e:
        raise InputError(f"{path}: not valid JSON: {e}")


def positive(values):
    """The values with non-positive or non-finite ones as NaN (not drawn on a log axis)."""
    return [v if math.isfinite(v) and v > 0 else math.nan for v in values]


def series_of(header, cols):
    """(column, label, colour, width, style) of the series to draw: present columns with at
    least one positive value; a junction column equal to the tip's is folded into its label."""
    moving = "kin_tip_error" in cols
    table = MOVING_SERIES if moving else STATIC_SERIES
    out = []
    for c, label, colour, width, style in table:
        if c in cols and any(math.isfinite(v) and v > 0 for v in cols[c]):
            out.append([c, label, colour, width, style])
    junctions = [c for c in header if c.startswith("junction") and c.endswith("_error")
                 and not c.endswith("_goal_error")]
    for k, c in enumerate(junctions):
        if not any(math.isfinite(v) and v > 0 for v in cols[c]):
            continue
        j = c[len("junction"):-len("_error")]
        same = [s for s in out if cols[s[0]] == cols[c]]
        if same:
            # e.g. the last module's end is the tip: drawn once
            same[0][1] += f" (= module {j} end)"
            continue
        colour = JUNCTION_COLOURS[k % len(JUNCTION_COLOURS)]
        out.append([c, f"module {j} end vs its junction", colour, 1.0, "-"])
    return out


def decade_axis(ax, lo, hi):
    import matplotlib.ticker as mt
    lo = max(lo, FLOOR)
    lo_e = math.floor(math.log10(lo))
    hi_e = math.ceil(math.log10(max(hi, lo * 10)))
    if hi_e <= lo_e:
        hi_e = lo_e + 1
    ax.set_yscale("log")
    ax.set_ylim(10.0 ** lo_e, 10.0 ** hi_e)
    step = max(1, math.ceil((hi_e - lo_e) / 16))  # a label at every decade up to 16 decades
    ax.yaxis.set_major_locator(mt.FixedLocator([10.0 ** e for e in range(lo_e, hi_e + 1, step)]))
    ax.yaxis.set_major_formatter(mt.LogFormatterSciNotation(base=10))
    ax.yaxis.set_minor_locator(mt.LogLocator(base=10, subs=tuple(range(2, 10)), numticks=200))
    ax.yaxis.set_minor_formatter(mt.NullFormatter())


def value_range(cols, names):
    lo, hi = math.inf, -math.inf
    for c in names:
        for v in cols[c]:
            if math.isfinite(v) and v > 0:
                lo, hi = min(lo, v), max(hi, v)
    return lo, hi


def mark_summary(ax, summary, handles):
    """The end of the move, the tip moves, the settling time and the tolerance."""
    sim = summary.get("sim", {}) if isinstance(summary, dict) else {}
    mt = sim.get("move_time")
    if isinstance(mt, (int, float)) and mt > 0:
        handles.append(ax.axvline(mt, color="#444444", lw=1.2, ls="--", zorder=1,
                                  label=f"end of the move (t = {mt:g} s)"))
    moves = summary.get("tip_moves") or []
    for k, m in enumerate(moves):
        start, dur = m.get("start"), m.get("move_time")
        if not isinstance(start, (int, float)):
            continue
        end = start + dur if isinstance(dur, (int, float)) else start
        span = ax.axvspan(start, end, color="#00b0c0", alpha=0.15, lw=0, zorder=0,
                          label="tip moves (start to move end)" if k == 0 else None)
        ax.text(start, 0.98, f" tip move {k + 1}", transform=ax.get_xaxis_transform(),
                va="top", ha="left", fontsize=8, color="#007080")
        if k == 0:
            handles.append(span)
    st = summary.get("settling_time")
    if isinstance(st, (int, float)):
        handles.append(ax.axvline(st, color="#2a8a2a", lw=1.0, ls=":", zorder=1,
                                  label=f"settled (t = {st:.3g} s)"))
    tol = sim.get("settle_tol")
    if isinstance(tol, (int, float)) and tol > 0:
        handles.append(ax.axhline(tol, color="#2a8a2a", lw=1.0, ls="-.", zorder=1,
                                  label=f"settling tolerance ({tol:g})"))
        return tol
    return None


def figure(width, height, dpi=100):
    import matplotlib.pyplot as plt
    fig = plt.figure(figsize=(width / dpi, height / dpi), dpi=dpi)
    # the data on the left, the legend in its own column on the right
    ax = fig.add_axes([0.08, 0.11, 0.56, 0.80])
    return fig, ax


def finish(fig, ax, handles, out, title, xlabel_extra=""):
    ax.set_xlabel("time (s)" + xlabel_extra)
    ax.set_ylabel("error (model length units; a link is 1.5)")
    ax.grid(True, which="major", color="#d0d0d0", lw=0.6)
    ax.grid(True, which="minor", axis="y", color="#eeeeee", lw=0.4)
    ax.set_title(title, fontsize=11, loc="left")
    fig.legend(handles=handles, loc="upper left", bbox_to_anchor=(0.655, 0.91), fontsize=9,
               frameon=False, borderaxespad=0)
    tmp = out + ".tmp.png"
    fig.savefig(tmp, dpi=fig.dpi, metadata={"Software": None})
    os.replace(tmp, out)


def plot_one(log, summary, title, out, width, height):
    header, cols = read_log(log)
    series = series_of(header, cols)
    fig, ax = figure(width, height)
    t = cols["time"]
    handles = []
    for c, label, colour, lw, ls in series:
        (h,) = ax.plot(t, positive(cols[c]), color=colour, lw=lw, ls=ls, label=label, zorder=3)
        handles.append(h)
    lo, hi = value_range(cols, [s[0] for s in series])
    tol = mark_summary(ax, summary, handles) if summary else None
    if tol is not None:
        lo, hi = min(lo, tol), max(hi, tol)
    if not math.isfinite(lo):
        lo, hi = 1e-3, 1.0
    decade_axis(ax, lo, hi)
    if t:
        ax.set_xlim(t[0], t[-1] if t[-1] > t[0] else t[0] + 1)
    if not series:
        ax.text(0.5, 0.5, "no positive errors to plot", transform=ax.transAxes, ha="center")
    finish(fig, ax, handles, out, title)
    return fig, ax


def plot_two(a, b, out, width, height, title):
    import matplotlib.lines as ml
    ha, ca = read_log(a)
    hb, cb = read_log(b)
    series = [s for s in series_of(ha, ca) if s[0] in cb]
    fig, ax = figure(width, height)
    handles = []
    for c, label, colour, lw, _ in series:
        ax.plot(ca["time"], positive(ca[c]), color=colour, lw=lw, ls="-", zorder=3)
        ax.plot(cb["time"], positive(cb[c]), color=colour, lw=lw, ls=(0, (4, 2)), alpha=0.8, zorder=4)
        handles.append(ml.Line2D([], [], color=colour, lw=lw, label=label))
    handles.append(ml.Line2D([], [], color="black", lw=1.4, ls="-", label="A: " + os.path.basename(os.path.dirname(os.path.abspath(a))) + "/" + os.path.basename(a)))
    handles.append(ml.Line2D([], [], color="black", lw=1.4, ls=(0, (4, 2)), label="B: " + os.path.basename(os.path.dirname(os.path.abspath(b))) + "/" + os.path.basename(b)))
    names = [s[0] for s in series]
    la, ha_ = value_range(ca, names)
    lb, hb_ = value_range(cb, names)
    lo, hi = min(la, lb), max(ha_, hb_)
    if not math.isfinite(lo):
        lo, hi = 1e-3, 1.0
    decade_axis(ax, lo, hi)
    t_end = max(ca["time"][-1] if ca["time"] else 0, cb["time"][-1] if cb["time"] else 0)
    ax.set_xlim(0, t_end if t_end > 0 else 1)
    finish(fig, ax, handles, out, title or "A (solid) vs B (dashed)")
    return fig, ax


def main(argv):
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("logs", nargs="+", metavar="LOG.csv", help="one log, or two to overlay")
    p.add_argument("--out", required=True, help="PNG to write")
    p.add_argument("--summary", help="summary.json of a single log (default: beside it, if present)")
    p.add_argument("--title", default="")
    p.add_argument("--width", type=int, default=1200, help="pixels")
    p.add_argument("--height", type=int, default=700, help="pixels")
    args = p.parse_args(argv)
    if len(args.logs) > 2:
        p.error("one log, or two to compare")
    if args.width < 200 or args.height < 150:
        p.error("--width/--height: at least 200 x 150")
    try:
        import matplotlib
        matplotlib.use("Agg")
        import matplotlib.pyplot  # noqa: F401
    except ImportError:
        print("plot_log.py: matplotlib is not installed for " + sys.executable +
              " (Debian: apt-get install python3-matplotlib)", file=sys.stderr)
        return 3
    matplotlib.rcParams["svg.hashsalt"] = "hyperfit"
    try:
        if len(args.logs) == 1:
            summary = None
            spath = args.summary or os.path.join(os.path.dirname(os.path.abspath(args.logs[0])), "summary.json")
            if args.summary or os.path.exists(spath):
                summary = read_summary(spath)
            title = args.title or (summary.get("scenario", "") if isinstance(summary, dict) else "")
            if isinstance(summary, dict) and summary.get("description"):
                title += ("\n" if title else "") + summary["description"]
            plot_one(args.logs[0], summary, title or os.path.basename(args.logs[0]), args.out,
                     args.width, args.height)
        else:
            plot_two(args.logs[0], args.logs[1], args.out, args.width, args.height, args.title)
    except InputError as e:
        print(f"plot_log.py: {e}", file=sys.stderr)
        return 2
    except OSError as e:
        print(f"plot_log.py: {args.out}: cannot write: {e.strerror}", file=sys.stderr)
        return 2
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
