#!/usr/bin/env python3
"""Checks `hyperfit study`: the same seed gives the same curves and results whatever the job
count; every curve satisfies the generator's promises (starts at the origin along +x, arc
length within the asked range of the robot length, curvature bound); the summary adds up."""
import json
import subprocess
import sys

binary, workdir = sys.argv[1], sys.argv[2]
runs = []
for jobs in (1, 2):
    out = f"{workdir}/study_jobs{jobs}.json"
    subprocess.run([binary, "study", "--curves", "6", "--seed", "7", "--jobs", str(jobs), "--json", out],
                   check=True, stdout=subprocess.DEVNULL)
    runs.append(json.load(open(out)))
a, b = runs
strip = lambda c: {k: v for k, v in c.items() if not k.endswith("seconds")}  # wall times
assert [strip(c) for c in a["curves"]] == [strip(c) for c in b["curves"]], "results depend on the job count"
g, L = a["settings"]["generator"], a["settings"]["robot_length"]
for c in a["curves"]:
    cp = c["control_points"]
    assert len(cp) == g["degree"] + 1
    assert cp[0] == [0, 0, 0], cp[0]
    assert cp[1][1] == 0 and cp[1][2] == 0 and cp[1][0] > 0, cp[1]
    assert g["min_length"] * L - 1e-6 <= c["length"] <= g["max_length"] * L + 1e-6, c["length"]
    assert c["max_curvature"] <= g["max_curvature"] + 1e-12
    assert c["tip_error"] is not None and c["shape_rms"] is not None
s = a["summary"]
assert s["curves"] == 6 and s["solved"] == 6 and s["non_finite"] == 0
assert s["all_constraints_met"] == sum(c["all_met"] for c in a["curves"])
assert s["all_constraints_met"] + sum(s["failure_modes"].values()) == 6

# --shape: the single method's shape and the bound per curve, the verdict recomputed here
out = f"{workdir}/study_check_shape.json"  # not study_shape.json: independent_check_random_curves writes that, maybe at once
subprocess.run([binary, "study", "--curves", "6", "--seed", "7", "--shape", "6", "--json", out], check=True,
               stdout=subprocess.DEVNULL)
d = json.load(open(out))
ok = 0
for c in d["curves"]:
    rms, single, bound = c["shape_rms"], c["single_shape_rms"], c["bound_shape_rms"]
    assert single > 0 and bound > 0
    # the bound includes the method's own answer (on junction frames met to 1e-9, whose tangents
    # are the curve's exactly: a relative 1e-5 covers what that moves the link ends)
    assert bound <= rms * (1 + 1e-5), (bound, rms)
    verdict = rms <= 1.1 * single or (bound > 1.1 * single and rms <= 1.1 * bound)
    assert c["shape_ok"] == verdict, c
    ok += c["all_met"] and verdict
sc = d["summary"]["shape_check"]
assert d["summary"]["success"] == ok
assert sc["within_1.1_single"] + sc["within_1.1_bound_where_single_impossible"] + sc["failed"] == 6
print("study: deterministic across job counts, curves as generated, summary consistent, shape check consistent")
