#!/usr/bin/env bash
# The random-curve study of docs/robustness.md, one command: builds if needed, solves N random
# reachable degree-6 Bezier curves (hyperfit study) and rewrites the study section of
# docs/robustness.md (between the study:begin/end markers) with the figures and the command.
#   scripts/study.sh [curves (1000)] [seed (1)] [method (wholebody, the default)] [k (2)]
# Full results of every curve: $HYPERFIT_BUILD_DIR/study.json (default build/).
set -euo pipefail
cd "$(dirname "$0")/.."
curves=${1:-1000}
seed=${2:-1}
method=${3:-wholebody}
k=${4:-2}
scripts/setup.sh
build=${HYPERFIT_BUILD_DIR:-build}
cmd=(hyperfit study --curves "$curves" --seed "$seed" --method "$method" --k "$k" --json "$build/study.json")
set +e
"$build/${cmd[0]}" "${cmd[@]:1}" | tee "$build/study.txt"
rc=${PIPESTATUS[0]}
set -e
[ -s "$build/study.json" ] || { echo "study: no results" >&2; exit 1; }
python3 - "$build/study.json" docs/robustness.md "scripts/study.sh $curves $seed $method $k" "$(git rev-parse --short HEAD 2>/dev/null || echo unknown)" <<'PY'
import json, sys
res, doc, command, commit = sys.argv[1], sys.argv[2], sys.argv[3], sys.argv[4]
j = json.load(open(res))
st, sm = j["settings"], j["summary"]
g = st["generator"]
def e(x): return "n/a" if x is None else f"{x:.2e}"
lines = [
    "<!-- study:begin (written by scripts/study.sh: do not edit by hand) -->",
    f"Command: `{command}` (commit {commit}; {st['jobs']} jobs; full results in `build/study.json`).",
    "",
    f"{sm['curves']} random degree-{g['degree']} Bezier curves, seed {st['seed']}, method `{st['method']}`, "
    f"k = {st['k']}, modules of {st['module_joints']} joints, epsilon {st['epsilon']}, spacing {st['spacing']}, "
    f"robot length {st['robot_length']:g}; arc length {g['min_length']}..{g['max_length']} x robot length, "
    f"max curvature <= {g['max_curvature']} ({sm['rejected_walks']} walks rejected).",
    "",
    f"**All junction constraints met** ("
    + (f"the tip on the curve within {st['tolerances']['position']:g}; the module ends are frames the "
       "neighbouring modules share" if st['method'] == 'wholebody' else
       f"every full module's end within {st['tolerances']['position']:g} of its junction's point and "
       f"{st['tolerances']['rotation_rad']:g} rad of its frame, the tangent")
    + f"): **{sm['all_constraints_met']} / {sm['curves']} = {100 * sm['success_rate']:.1f} %**.",
    f"Non-finite results: {sm['non_finite']}; exceptions: {sm['curves'] - sm['solved']}.",
    "",
    "| failure mode (statuses of the modules that missed) | curves |",
    "| --- | ---: |",
]
modes = sm["failure_modes"] or {"none": 0}
for m, c in sorted(modes.items(), key=lambda kv: -kv[1]):
    lines.append(f"| {m} | {c} |")
lines += ["", "Module statuses over all curves: " +
          ", ".join(f"{k} {v}" for k, v in sorted(sm["module_status"].items())) + ".", "",
          "| per curve | median | p90 | p99 | max |", "| --- | ---: | ---: | ---: | ---: |"]
for key, name in [("tip_error", "tip error (model units)"), ("tip_angle_error", "tip angle error (rad)"),
                  ("max_junction_pos_error", "worst junction position error"),
                  ("max_junction_rot_error", "worst junction rotation error (rad)"),
                  ("shape_rms", "shape RMS (link ends to curve)"), ("shape_max", "shape max"),
                  ("solve_seconds", "solve time (s, one thread)")]:
    d = sm[key]
    lines.append(f"| {name} | {e(d['median'])} | {e(d['p90'])} | {e(d['p99'])} | {e(d['max'])} |")
lines += ["", f"Wall time {sm['wall_seconds']:.1f} s.", "<!-- study:end -->"]
text = open(doc).read()
a, b = text.index("<!-- study:begin"), text.index("<!-- study:end -->") + len("<!-- study:end -->")
open(doc, "w").write(text[:a] + "\n".join(lines) + text[b:])
print(f"study: wrote {doc}")
PY
exit $rc
