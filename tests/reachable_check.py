#!/usr/bin/env python3
"""Checks `hyperfit study --reachable`: the report is well formed; the same seed gives the same
curves and results whatever the job count; every joint vector lies within its amplitude; the
link ends the spline went through are the generating configuration's, by this script's own
forward kinematics (scripts/check_solution.py's XML parse, no hyperfit code), and that
configuration's shape RMS on the curve is below 1e-6; bad options exit 2 with one line.

usage: reachable_check.py HYPERFIT SOURCE_DIR WORK_DIR"""
import json
import math
import os
import subprocess
import sys

binary, source, workdir = sys.argv[1], sys.argv[2], sys.argv[3]
sys.path.insert(0, os.path.join(source, "scripts"))
from check_solution import forward, load_robot, norm, sub  # noqa: E402

AMPLITUDES = [10, 45]
CURVES = 3


def study(jobs):
    out = f"{workdir}/reachable_jobs{jobs}.json"
    subprocess.run([binary, "study", "--reachable", "--curves", str(CURVES), "--amplitudes", "10,45", "--seed", "1",
                    "--jobs", str(jobs), "--json", out], check=True, stdout=subprocess.DEVNULL)
    with open(out) as f:
        return json.load(f)


def strip(x):
    """The report without its wall times and job count."""
    if isinstance(x, dict):
        return {k: strip(v) for k, v in x.items()
                if not (k.endswith("seconds") or k in ("solve_ms", "jobs"))}
    if isinstance(x, list):
        return [strip(v) for v in x]
    return x


a, b = study(1), study(2)
assert strip(a) == strip(b), "results depend on the job count"

s = a["settings"]
assert s["seed"] == 1 and s["curves"] == CURVES and s["amplitudes_deg"] == AMPLITUDES, s
methods = s["methods"]
assert methods[0] == "modular" and "single" in methods and "paper" in methods, methods
assert len(a["summary"]) == len(AMPLITUDES) * len(methods)
assert len(a["curves"]) == len(AMPLITUDES) * CURVES

robot = load_robot(os.path.join(source, "models/snake24.xml"))
worst = 0.0
for c in a["curves"]:
    q, amp = c["q"], c["amplitude_deg"]
    assert len(q) == 24 and all(abs(v) <= math.radians(amp) + 1e-12 for v in q), (amp, q)
    ends = forward(robot, c["base"], q)[0]
    assert len(ends) == len(c["link_ends"]) == 25
    for e, k in zip(ends, c["link_ends"]):
        assert norm(sub(e, k)) < 1e-9, (e, k)
    assert c["generator_shape_rms"] is not None and c["generator_shape_rms"] < 1e-6, c["generator_shape_rms"]
    worst = max(worst, c["generator_shape_rms"])
    assert c["length"] >= 24 * 1.5 - 1e-9
    assert set(c["methods"]) == set(methods)
    for name, r in c["methods"].items():
        assert "error" not in r, (name, r)
        assert r["shape_rms"] is not None and r["shape_rms"] >= 0 and r["shape_max"] >= r["shape_rms"] - 1e-12
        assert len(r["q"]) == 24 and isinstance(r["all_met"], bool)
# the summary counts what the curves say
for row in a["summary"]:
    mine = [c["methods"][row["method"]] for c in a["curves"] if c["amplitude_deg"] == row["amplitude_deg"]]
    assert row["curves"] == CURVES and row["solved"] == CURVES
    assert row["all_met"] == sum(r["all_met"] for r in mine)
    assert abs(row["shape_rms"]["max"] - max(r["shape_rms"] for r in mine)) < 1e-12

# bad options: exit 2, one line
for bad in (["--amplitudes", "0"], ["--amplitudes", "95"], ["--amplitudes", "10,nan"], ["--curves", "0"],
            ["--method", "single"]):
    p = subprocess.run([binary, "study", "--reachable"] + bad, capture_output=True, text=True)
    assert p.returncode == 2, (bad, p.returncode, p.stdout, p.stderr)
    assert p.stderr.count("\n") == 1 and p.stdout == "", (bad, p.stderr)
print(f"study --reachable: deterministic across job counts, link ends the generating configuration's, "
      f"its shape RMS at most {worst:.1e}, bad options exit 2")
