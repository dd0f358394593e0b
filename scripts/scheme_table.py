#!/usr/bin/env python3
"""Prints docs/scheme.md's method x curve x k table from real `hyperfit solve` runs.

usage: scripts/scheme_table.py [BUILD_DIR]   (default build/; run from the project root)
Every row is one command, printed in the table's last column. Times are wall times of one
solve on this machine (noisy; the benchmark states ratios).
"""
import json
import subprocess
import sys

build = sys.argv[1] if len(sys.argv) > 1 else "build"
ROWS = []
for curve in ("2d", "3d"):
    for k in (1, 2, 3):
        ROWS.append((curve, f"--k {k} --bound 50"))
    ROWS.append((curve, "--k 2 --beam 2"))
    ROWS.append((curve, "--k 2 --beam 4"))
    ROWS.append((curve, "--k 2 --rolls 1"))
    for k in (1, 2, 3):
        ROWS.append((curve, f"--k {k} --junctions paper"))
    for method in ("paper", "single", "fit-only", "wln-only"):
        for k in (1, 2, 3):
            ROWS.append((curve, f"--method {method} --k {k}"))

print("| curve | options | RMS | max | Fréchet | junction pos / rot (max) | tip | all met | bound RMS (ratio) "
      "| largest module ms | total ms | largest module evals |")
print("|---|---|---|---|---|---|---|---|---|---|---|---|")
for curve, opts in ROWS:
    cmd = [f"{build}/hyperfit", "solve", f"scenarios/paper_{curve}.yaml", "--threads", "1"] + opts.split()
    d = json.loads(subprocess.run(cmd, check=True, capture_output=True, text=True).stdout)
    mods = [m for m in d["modules"] if m["kind"] == "full"]
    jp = max(m["junction_pos_error"] for m in mods)
    jr = max(m["junction_rot_error"] for m in mods)
    bound = "-"
    if "bound" in d:
        bound = f"{d['bound']['rms']:.4f} ({d['bound']['rms_over_bound']:.3f})"
    t = d["time"]
    print(f"| {curve} | `{opts.replace(' --bound 50', '')}` | {d['shape']['rms']:.4f} | {d['shape']['max']:.3f} "
          f"| {d['shape']['frechet']:.3f} | {jp:.1e} / {jr:.1e} | {d['tip_error']:.1e} "
          f"| {'yes' if d['all_constraints_met'] else 'no'} | {bound} | {t['max_module'] * 1e3:.2f} "
          f"| {t['total'] * 1e3:.1f} | {d['max_module_evaluations']} |")
