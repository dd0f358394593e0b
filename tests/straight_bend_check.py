#!/usr/bin/python3
"""Straight-then-bend windows: an insertion-like path (a straight stretch of the robot's length
along x, then a gentle 3-D Bezier bend) seen through 9 windows of 40 units that slide along it,
each solved statically as a polyline scenario. With the whole-body method every module reports
converged and every constraint is met on every window (the modular method's fixed end tangents
leave a stretched module no room to turn on some of them; printed for comparison).

usage: straight_bend_check.py HYPERFIT SOURCE_DIR WORK_DIR [--doc]
--doc also rewrites the table in docs/results.md (between its straight-bend markers).
"""
import json
import math
import os
import subprocess
import sys

ROBOT = 36.0      # the 24-joint snake's length (24 links of 1.5)
WINDOW = 40.0     # each window's length along the path
WINDOWS = 9       # window starts 0, 4, ..., 32 along the path
BEND = [[36, 0, 0], [44, 0, 0], [50, 4, 2], [54, 10, 5], [56, 16, 8]]  # a gentle 3-D bend


def bezier(ctrl, n):
    m = len(ctrl) - 1
    out = []
    for k in range(n):
        t = k / (n - 1)
        out.append([sum(math.comb(m, i) * t ** i * (1 - t) ** (m - i) * ctrl[i][d] for i in range(m + 1))
                    for d in range(3)])
    return out


def path():
    pts = [[0.02 * i, 0.0, 0.0] for i in range(int(ROBOT / 0.02) + 1)] + bezier(BEND, 2000)[1:]
    arc = [0.0]
    for a, b in zip(pts, pts[1:]):
        arc.append(arc[-1] + math.dist(a, b))
    return pts, arc


def window_scenario(pts, arc, start, source, method):
    i0 = next(i for i, s in enumerate(arc) if s >= start)
    i1 = next((i for i, s in enumerate(arc) if s >= start + WINDOW), len(pts))
    points = [[round(v, 6) for v in p] for p in pts[i0:i1:10]]
    return (f"model: {os.path.join(source, 'models', 'scene.xml')}\n"
            f"curve: {{type: polyline, spacing: 0.02, points: {json.dumps(points)}}}\n"
            f"base: {{align: tangent}}\nscheme: {{method: {method}, module_joints: 8, k: 2}}\n")


def solve(hyperfit, scenario):
    p = subprocess.run([hyperfit, "solve", scenario], capture_output=True, text=True)
    if p.returncode != 0:
        sys.exit(f"{scenario}: exit {p.returncode}: {p.stderr.strip()}")
    return json.loads(p.stdout)


def main():
    hyperfit, source, work = sys.argv[1:4]
    os.makedirs(work, exist_ok=True)
    pts, arc = path()
    failed, rows = [], []
    for k in range(WINDOWS):
        start = k * (ROBOT - 4) / (WINDOWS - 1)
        line = [f"window {k} from {start:4.1f}:"]
        row = [str(k), f"{start:.1f}"]
        for method in ("wholebody", "modular"):
            scenario = os.path.join(work, f"straight_bend_{k}_{method}.yaml")
            with open(scenario, "w") as f:
                f.write(window_scenario(pts, arc, start, source, method))
            d = solve(hyperfit, scenario)
            statuses = [m["status"] for m in d["modules"]]
            line.append(f"{method} {'/'.join(statuses)} rms {d['shape']['rms']:.4f}")
            row += [" / ".join(statuses), "yes" if d["all_constraints_met"] else "no", f"{d['shape']['rms']:.4f}"]
            if method == "wholebody" and (not d["all_constraints_met"] or any(s != "converged" for s in statuses)):
                failed.append(f"window {k}: {statuses}, all met {d['all_constraints_met']}")
        print("  ".join(line))
        rows.append("| " + " | ".join(row) + " |")
    if "--doc" in sys.argv:
        write_doc(os.path.join(source, "docs", "results.md"), rows)
    for f in failed:
        print("FAIL:", f)
    sys.exit(1 if failed else 0)


def write_doc(doc, rows):
    text = open(doc).read()
    begin, end = "<!-- straight-bend:begin -->", "<!-- straight-bend:end -->"
    table = "\n".join([begin, "", "| window | from | wholebody statuses | all met | RMS | modular statuses "
                        "| all met | RMS |", "|---|---|---|---|---|---|---|---|"] + rows + ["", end])
    if begin in text:
        text = text[:text.index(begin)] + table + text[text.index(end) + len(end):]
    else:
        text = text.rstrip("\n") + "\n\n## Straight-then-bend windows\n\n" + INTRO + "\n\n" + table + "\n"
    open(doc, "w").write(text)
    print("wrote", doc)


INTRO = """An insertion-like path: a straight stretch of the robot's length (36) along x, then a gentle
3-D Bezier bend, seen through 9 windows of 40 units that slide along it, each solved statically
as a polyline scenario with the default whole-body method and with the fixed-junction `modular`
one. `tests/straight_bend_check.py build/hyperfit "$PWD" /tmp/sb --doc` rewrites this table (the
ctest `straight_bend_windows` runs it and fails if a whole-body module does not converge). A
nearly straight segment stretches a fixed-junction module to its full length, which leaves it
no room to turn towards its end tangent; shared junction frames leave every module room. The
last window's curve (32.7 units) is shorter than the robot (36): its last links are held
straight beyond the curve's end, and both RMS figures count their distance to it."""


if __name__ == "__main__":
    main()
