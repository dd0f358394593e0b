#!/usr/bin/python3
"""Straight-then-bend windows: an insertion-like path (a straight stretch of the robot's length
along x, then a gentle 3-D Bezier bend) seen through 9 windows of 40 units that slide along it,
each solved statically as a polyline scenario. With the whole-body method every module reports
converged and every constraint is met on every window (the modular method's fixed end tangents
leave a stretched module no room to turn on some of them; printed for comparison).

usage: straight_bend_check.py HYPERFIT SOURCE_DIR WORK_DIR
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
    failed = []
    for k in range(WINDOWS):
        start = k * (ROBOT - 4) / (WINDOWS - 1)
        line = [f"window {k} from {start:4.1f}:"]
        for method in ("wholebody", "modular"):
            scenario = os.path.join(work, f"straight_bend_{k}_{method}.yaml")
            with open(scenario, "w") as f:
                f.write(window_scenario(pts, arc, start, source, method))
            d = solve(hyperfit, scenario)
            statuses = [m["status"] for m in d["modules"]]
            line.append(f"{method} {'/'.join(statuses)} rms {d['shape']['rms']:.4f}")
            if method == "wholebody" and (not d["all_constraints_met"] or any(s != "converged" for s in statuses)):
                failed.append(f"window {k}: {statuses}, all met {d['all_constraints_met']}")
        print("  ".join(line))
    for f in failed:
        print("FAIL:", f)
    sys.exit(1 if failed else 0)


if __name__ == "__main__":
    main()
