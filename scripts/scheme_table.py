#!/usr/bin/env python3
"""Prints docs/scheme.md's method x curve x k table from real `hyperfit solve` runs.

usage: scripts/scheme_table.py [BUILD_DIR]   (default build/; run from the project root)
Every row is one command, printed in the table's last column. Times are wall times of one
solve on this machine (noisy; the benchmark states ratios).
"""
import json
import os
import subprocess
import sys
import tempfile

build = sys.argv[1] if len(sys.argv) > 1 else "build"
ROWS = []
for curve in ("2d", "3d"):
    for k in (1, 2, 3):
        ROWS.append((curve, f"--k {k} --bound 50"))
    ROWS.append((curve, "--k 2 --beam 4"))
    ROWS.append((curve, "--k 2 --beam 8"))
    ROWS.append((curve, "--k 2 --rolls 1"))
    ROWS.append((curve, "--k 2 --junctions shared-roll"))
    for k in (1, 2, 3):
        ROWS.append((curve, f"--k {k} --junctions paper"))
    for method in ("paper", "single", "fit-only", "wln-only"):
        for k in (1, 2, 3):
            ROWS.append((curve, f"--method {method} --k {k}"))

# other joint layouts from the generator, on the same curves (no code change)
tmp = tempfile.mkdtemp(prefix="hyperfit_layouts_")
for pattern in ("pitch-yaw", "universal"):
    scene = os.path.join(tmp, f"scene_{pattern}.xml")
    subprocess.run([f"{build}/src/hyperfit_gen", "--joints", "24", "--module", "8", "--pattern", pattern,
                    "--out", os.path.join(tmp, f"snake_{pattern}.xml"), "--scene", scene], check=True)
    for curve in ("2d", "3d"):
        text = open(f"scenarios/paper_{curve}.yaml").read().replace("../models/scene.xml", scene)
        path = os.path.join(tmp, f"{pattern}_{curve}.yaml")
        open(path, "w").write(text)
        for opts in ("--k 2 --bound 50", "--k 2 --junctions paper", "--method single --k 2"):
            ROWS.append((curve, opts, path, pattern))

# the planner's stages and the extra starts one at a time (scheme.junctions / scheme.refine keys)
for curve in ("2d", "3d"):
    for label, keys in (("junctions.guided true: the guided plan first", "junctions: {guided: true}"),
                        ("junctions.compare_shared true: the shared-roll search beside the free one",
                         "junctions: {compare_shared: true}"),
                        ("the previous defaults: compare_shared true, test_iterations 20, beam 4, reached_per_base 5, "
                         "refine.starts 4 of 3 iterations",
                         "junctions: {compare_shared: true, test_iterations: 20, beam: 4, reached_per_base: 5}\n"
                         "  refine: {starts: 4, start_iterations: 3}"),
                        ("junctions.seed_modules false: each planned module runs its own grid fit",
                         "junctions: {seed_modules: false}"),
                        ("junctions.test_k 1: the planner's coarse fits, so the planned modules' fits, at k = 1",
                         "junctions: {test_k: 1}"),
                        ("junctions.give_up_iteration 0: the planner's tests never give up",
                         "junctions: {give_up_iteration: 0}"),
                        ("grid.end_weight 1, junctions.seed_modules false: constraint-aware last window of "
                         "the modules' own fits", "grid: end_weight 1"),
                        ("refine.starts 0: one start per module", "refine: {starts: 0}"),
                        ("refine.starts 0, --junctions paper: the plain modular scheme", "refine: {starts: 0}")):
        text = open(f"scenarios/paper_{curve}.yaml").read().replace("../models/", os.path.abspath("models") + "/")
        if keys.startswith("grid:"):  # a key of the scenario's own grid mapping
            text = text.replace("step_deg: 5}", "step_deg: 5, end_weight: 1}")
            text = text.replace("  threads: 0", "  threads: 0\n  junctions: {seed_modules: false}")
        else:
            text = text.replace("  threads: 0", "  threads: 0\n  " + keys)
        path = os.path.join(tmp, f"{label.split(':')[0].replace(' ', '_').replace(',', '')}_{curve}.yaml")
        open(path, "w").write(text)
        ROWS.append((curve, "--k 2 --junctions paper" if "paper" in label else "--k 2 --bound 50", path, label))

# Chan & Dubey's joint-limit criterion in place of Eq. 8 (scheme.wln.criterion)
for curve in ("2d", "3d"):
    text = open(f"scenarios/paper_{curve}.yaml").read().replace("../models/", os.path.abspath("models") + "/")
    text = text.replace("  threads: 0", "  threads: 0\n  wln: {criterion: chan-dubey}")
    path = os.path.join(tmp, f"chan_dubey_{curve}.yaml")
    open(path, "w").write(text)
    for opts in ("--k 2", "--k 2 --junctions paper"):
        ROWS.append((curve, opts, path, "wln.criterion chan-dubey"))

print("| curve | options | RMS | max | Fréchet | junction pos / rot (max) | tip | all met | bound RMS (ratio) "
      "| largest module ms | total ms | largest module evals |")
print("|---|---|---|---|---|---|---|---|---|---|---|---|")
for row in ROWS:
    curve, opts = row[0], row[1]
    scenario = row[2] if len(row) > 2 else f"scenarios/paper_{curve}.yaml"
    label = opts.replace(" --bound 50", "")
    if len(row) > 3:
        label += f" ({row[3]} robot)" if row[3] in ("pitch-yaw", "universal") else f" ({row[3]})"
    cmd = [f"{build}/hyperfit", "solve", scenario, "--threads", "1"] + opts.split()
    d = json.loads(subprocess.run(cmd, check=True, capture_output=True, text=True).stdout)
    mods = [m for m in d["modules"] if m["kind"] == "full"]
    jp = max(m["junction_pos_error"] for m in mods)
    jr = max(m["junction_rot_error"] for m in mods)
    bound = "-"
    if "bound" in d:
        bound = f"{d['bound']['rms']:.4f} ({d['bound']['rms_over_bound']:.3f})"
    t = d["time"]
    print(f"| {curve} | `{label}` | {d['shape']['rms']:.4f} | {d['shape']['max']:.3f} "
          f"| {d['shape']['frechet']:.3f} | {jp:.1e} / {jr:.1e} | {d['tip_error']:.1e} "
          f"| {'yes' if d['all_constraints_met'] else 'no'} | {bound} | {t['max_module'] * 1e3:.2f} "
          f"| {t['total'] * 1e3:.1f} | {d['max_module_evaluations']} |")
