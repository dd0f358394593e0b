#!/usr/bin/env python3
"""Prints docs/scenarios.md's tables (Markdown) from the committed renders/<scenario>/summary.json.

usage: scripts/scenario_table.py [renders/NAME/summary.json ...]   (default: every renders/*/summary.json)
"""
import glob
import json
import os
import sys


def g(x):
    """A number in 3 significant digits (scientific below 1e-3), '-' for null."""
    if x is None:
        return "-"
    if x != 0 and abs(x) < 1e-3:
        return "%.1e" % x
    return "%.3g" % x


def main(paths):
    root = os.path.join(os.path.dirname(os.path.abspath(__file__)), "..")
    if not paths:
        paths = sorted(glob.glob(os.path.join(root, "renders", "*", "summary.json")))
    rows, moves = [], []
    for p in paths:
        with open(p) as f:
            s = json.load(f)
        if "motion" in s:
            continue  # a moving scenario: scripts/moving_table.py
        sol, fin = s["solver"], s["final"]
        name = s["scenario"]
        robot = "%d joints, %d modules" % (len(sol["q"]), len(sol["modules"]))
        junction = max(m["junction_pos_error"] for m in sol["modules"])
        counts = {}
        for m in sol["modules"]:
            counts[m["status"]] = counts.get(m["status"], 0) + 1
        statuses = ", ".join("%d %s" % (n, st) for st, n in counts.items())
        sim = "gravity" + (" + compensation" if s["sim"]["gravity_compensation"] else "") if s["sim"]["gravity"] else ""
        rows.append("| %s | %s | %s | %s | %s | %s | %s | %s | %s | %s |" % (
            name, robot, statuses, g(sol["shape"]["rms"]), g(sol["tip_error"]), g(junction),
            g(fin["tip_error"]), g(fin["tip_goal_error"]), g(s["settling_time"]), sim or "-"))
        for k, m in enumerate(s.get("tip_moves", [])):
            moves.append("| %s | %d | %g s | [%s] | %s | %s | %s | %s | %s |" % (
                name, k + 1, m["start"], ", ".join("%g" % v for v in m["target"]), m["status"],
                g(m["kinematic_tip_error"]), g(m["tip_goal_error"]), g(m["body_motion"]), g(m["kinematic_body_motion"])))
    print("| scenario | robot | module statuses | shape RMS | solver tip error | max junction error "
          "| final tip_error | final tip_goal_error | settling time (s) | gravity |")
    print("|---|---|---|---|---|---|---|---|---|---|")
    print("\n".join(rows))
    if moves:
        print()
        print("| scenario | move | start | target | status | kinematic tip error | simulated tip_goal_error "
              "at the move's end | body motion (simulated) | body motion (kinematic) |")
        print("|---|---|---|---|---|---|---|---|---|")
        print("\n".join(moves))


if __name__ == "__main__":
    main(sys.argv[1:])
