#!/usr/bin/python3
"""Random follow-the-leader paths through the control loop (docs/moving.md, "Random paths").

Each path is the shipped follow_the_leader scenario with its Bezier replaced: it leaves the
lead-in along its tangent (+x), then its control polygon turns by at most --max-turn degrees per
leg of --leg units, about a random axis (3-D). The base roll is left to the project (no
`base.roll_deg`). Every path runs headless (`hyperfit run --no-render`); the study writes one row
per path and the medians and worst cases over the paths as JSON, prints a Markdown table, and
with --doc rewrites the table in docs/moving.md between its `paths` markers. With --check it
exits 1 when a path misses one of the motion bars (listed in BARS).

  scripts/motion_study.py --paths 20 --seed 1 [--jobs 2] [--doc] [--check]
"""
import argparse
import concurrent.futures
import json
import math
import pathlib
import subprocess
import sys

import numpy as np

ROOT = pathlib.Path(__file__).resolve().parent.parent
SCENARIO = ROOT / "scenarios" / "follow_the_leader.yaml"
# leg lengths and turns: the control polygon of the shipped path has a 10-unit first leg along
# the lead-in and four legs of about 7.5 units (a path of about 38 units: the 36-unit robot
# covers it at the end of the insertion)
FIRST_LEG = 10.0
LEGS = 4


def control_points(rng, leg, max_turn_deg):
    """A Bezier control polygon tangent to the lead-in whose legs turn by at most max_turn_deg."""
    pts = [np.zeros(3), np.array([FIRST_LEG, 0.0, 0.0])]
    d = np.array([1.0, 0.0, 0.0])
    for _ in range(LEGS):
        # a random axis perpendicular to the leg before, a random turn within the bound
        a = rng.normal(size=3)
        a -= a.dot(d) * d
        a /= np.linalg.norm(a)
        turn = math.radians(rng.uniform(0.3, 1.0) * max_turn_deg)
        d = d * math.cos(turn) + np.cross(a, d) * math.sin(turn)
        pts.append(pts[-1] + leg * d)
    return [[round(float(x), 6) for x in p] for p in pts]


def scenario_text(name, points):
    """The shipped scenario with this path and no hand-picked base roll."""
    out, skip = ["# A random follow-the-leader path (scripts/motion_study.py)."], False
    for line in SCENARIO.read_text().splitlines():
        s = line.strip()
        if len(out) == 1 and s.startswith("#"):
            continue  # the shipped path's description
        if skip and s.startswith("#") and line.startswith("   "):
            continue  # the roll's comment lines
        skip = False
        if s.startswith("name:"):
            line = f"name: {name}"
        elif s.startswith("model:"):
            line = f"model: {(ROOT / 'models' / 'scene_insertion.xml').as_posix()}"
        elif s.startswith("control_points:"):
            line = f"  control_points: {json.dumps(points)}"
        elif s.startswith("roll_deg:"):
            skip = True
            continue
        out.append(line)
    return "\n".join(out) + "\n"


def run_path(binary, out_dir, i, points):
    name = f"path_{i:02d}"
    d = out_dir / name
    d.mkdir(parents=True, exist_ok=True)
    scen = d / "scenario.yaml"
    scen.write_text(scenario_text(name, points))
    p = subprocess.run([binary, "run", str(scen), "--no-render", "--out", str(d)], capture_output=True, text=True)
    summary = d / "summary.json"
    if p.returncode != 0 and not summary.is_file():
        return {"path": name, "control_points": points, "error": (p.stderr or p.stdout).strip()[-300:]}
    row = row_of(name, points, json.loads(summary.read_text()), json.loads((d / "timing.json").read_text()))
    row["tick_fractions"] = tick_fractions(d / "log.csv", row["period"])
    return row


def tick_fractions(log_csv, period):
    """Every tick's own compute time (log.csv's solve_seconds, wall) as a fraction of the period."""
    with open(log_csv) as f:
        col = f.readline().strip().split(",").index("solve_seconds")
        return [float(line.split(",")[col]) / period for line in f if line.strip()]


def row_of(name, points, s, w):
    c, t = s["control"], s["ticks"]
    wc = w.get("control", {})
    return {
        "path": name,
        "control_points": points,
        "status": s["status"],
        "base_roll_deg": s.get("base_roll_deg"),
        "ticks": c["ticks"],
        "period": c["period_seconds"],
        "all_met_fraction": c["all_met_ticks"] / c["ticks"],
        "cold_on_tick": c.get("cold_on_tick"),
        "plans": c.get("plans"),
        "overruns": wc.get("overruns"),
        "chatter": c.get("chatter"),
        "target_speed_max": c.get("target_speed_max"),
        "joint_speed_limit": c.get("joint_speed_limit"),
        "kin_shape_rms_median": t["kin_shape_rms"]["median"],
        "kin_shape_max_worst": t["kin_shape_max"]["worst"],
        "tip_error_median": t["tip_error"]["median"],
        "tip_error_worst": t["tip_error"]["worst"],
        "shape_rms_median": t["shape_rms"]["median"],
    }


# the motion bars every path must meet: (what, test on a row)
BARS = [
    ("no cold solve on a tick", lambda r: r["cold_on_tick"] == 0),
    ("overruns <= 0.5 % of ticks", lambda r: r["overruns"] is not None and r["overruns"] <= 0.005 * r["ticks"]),
    ("chatter <= 1.25", lambda r: r["chatter"] is not None and r["chatter"] <= 1.25),
    ("target speed within the joint speed limit",
     lambda r: r["target_speed_max"] is not None and r["target_speed_max"] <= r["joint_speed_limit"] * (1 + 1e-9)),
    ("every junction met on >= 98 % of ticks", lambda r: r["all_met_fraction"] >= 0.98),
    ("kinematic shape max <= 0.8", lambda r: r["kin_shape_max_worst"] <= 0.8),
    ("simulated tip within 0.3, median <= 0.02", lambda r: r["tip_error_worst"] <= 0.3 and r["tip_error_median"] <= 0.02),
    ("simulated shape RMS median <= 1.2 x kinematic", lambda r: r["shape_rms_median"] <= 1.2 * r["kin_shape_rms_median"]),
]


def fmt(v, spec):
    return "–" if v is None else format(v, spec)


def table(rows):
    head = ("| path | base roll (deg) | junctions met | cold on tick | overruns | chatter | target speed max (rad/s) | "
            "kinematic shape RMS median / max worst | simulated tip error median / worst | simulated shape RMS median |")
    lines = [head, "|" + "---|" * 10]
    for r in rows:
        if "error" in r:
            lines.append(f"| {r['path']} | error: {r['error'][:60]} |" + " |" * 8)
            continue
        lines.append(
            f"| {r['path']} | {fmt(r['base_roll_deg'], '.1f')} | {100 * r['all_met_fraction']:.1f} % | "
            f"{fmt(r['cold_on_tick'], 'd')} | {fmt(r['overruns'], 'd')} | {fmt(r['chatter'], '.3f')} | "
            f"{fmt(r['target_speed_max'], '.2f')} | {r['kin_shape_rms_median']:.3f} / {r['kin_shape_max_worst']:.2f} | "
            f"{r['tip_error_median']:.4f} / {r['tip_error_worst']:.3f} | {r['shape_rms_median']:.3f} |")
    return "\n".join(lines)


def aggregate(rows):
    ok = [r for r in rows if "error" not in r]
    keys = ["all_met_fraction", "chatter", "target_speed_max", "kin_shape_rms_median", "kin_shape_max_worst",
            "tip_error_median", "tip_error_worst", "shape_rms_median", "overruns", "cold_on_tick"]
    out = {"paths": len(rows), "errors": len(rows) - len(ok)}
    ticks = np.concatenate([r["tick_fractions"] for r in ok]) if ok else np.zeros(0)
    if ticks.size:
        # the distribution of every path's tick times, as fractions of the control period
        out["tick_time_over_period"] = {name: float(np.quantile(ticks, q)) for name, q in
                                        (("p50", 0.5), ("p99", 0.99), ("p99.9", 0.999), ("max", 1.0))}
    for k in keys:
        v = [r[k] for r in ok if r[k] is not None]
        if v:
            worst = min(v) if k == "all_met_fraction" else max(v)
            out[k] = {"median": float(np.median(v)), "worst": worst}
    return out


def summary_line(agg):
    """The medians and worst cases over the paths, and the tick-time distribution."""
    parts = []
    for k, label, spec in (("chatter", "chatter", ".3f"), ("kin_shape_rms_median", "kinematic shape RMS", ".3f"),
                           ("tip_error_worst", "simulated tip error (worst per path)", ".3f"),
                           ("shape_rms_median", "simulated shape RMS", ".3f")):
        if k in agg:
            parts.append(f"{label}: median {format(agg[k]['median'], spec)}, worst {format(agg[k]['worst'], spec)}")
    if "all_met_fraction" in agg:
        parts.append(f"ticks with every junction met: median {100 * agg['all_met_fraction']['median']:.1f} %, "
                     f"worst {100 * agg['all_met_fraction']['worst']:.1f} %")
    t = agg.get("tick_time_over_period")
    if t:
        parts.append("tick time / period over all ticks: " + ", ".join(f"{k} {v:.3f}" for k, v in t.items()))
    return "Over the paths: " + "; ".join(parts) + "."


def write_doc(text):
    doc = ROOT / "docs" / "moving.md"
    s = doc.read_text()
    begin, end = "<!-- paths:begin -->", "<!-- paths:end -->"
    if begin not in s or end not in s:
        sys.exit(f"{doc}: no {begin} / {end} markers")
    doc.write_text(s[: s.index(begin) + len(begin)] + "\n" + text + "\n" + s[s.index(end):])


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--paths", type=int, default=20)
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument("--leg", type=float, default=7.5, help="control-polygon leg after the first (units)")
    ap.add_argument("--max-turn", type=float, default=35.0, help="largest turn between legs (deg)")
    ap.add_argument("--jobs", type=int, default=1, help="paths run at the same time")
    ap.add_argument("--binary", default=str(ROOT / "build" / "hyperfit"))
    ap.add_argument("--out", default=str(ROOT / "build" / "motion_study"))
    ap.add_argument("--json", help="write the rows and the aggregate here (default: OUT/study.json)")
    ap.add_argument("--doc", action="store_true", help="rewrite the table in docs/moving.md")
    ap.add_argument("--check", action="store_true", help="exit 1 unless every path meets every bar")
    a = ap.parse_args()
    if a.paths < 1 or a.jobs < 1 or not a.leg > 0 or not 0 < a.max_turn <= 90:
        sys.exit("motion_study.py: --paths and --jobs must be >= 1, --leg > 0, --max-turn in (0, 90]")
    out = pathlib.Path(a.out)
    rng = np.random.default_rng(a.seed)
    paths = [control_points(rng, a.leg, a.max_turn) for _ in range(a.paths)]
    with concurrent.futures.ThreadPoolExecutor(a.jobs) as ex:
        rows = list(ex.map(lambda ip: run_path(a.binary, out, *ip), enumerate(paths)))
    agg = aggregate(rows)
    result = {"seed": a.seed, "leg": a.leg, "max_turn_deg": a.max_turn, "aggregate": agg,
              "rows": [{k: v for k, v in r.items() if k != "tick_fractions"} for r in rows]}
    pathlib.Path(a.json or out / "study.json").write_text(json.dumps(result, indent=1) + "\n")
    text = table(rows) + "\n\n" + summary_line(agg)
    note = (f"\n{a.paths} paths, seed {a.seed}, legs of {a.leg:g} turning by at most {a.max_turn:g} deg "
            f"(`scripts/motion_study.py --paths {a.paths} --seed {a.seed} --doc`); overruns are wall times on the "
            "machine that ran it.\n\n")
    print(text)
    if a.doc:
        write_doc(note + text + "\n")
    failed = []
    for r in rows:
        if "error" in r:
            failed.append(f"{r['path']}: {r['error']}")
            continue
        failed += [f"{r['path']}: {what}" for what, ok in BARS if not ok(r)]
    for f in failed:
        print("miss:", f, file=sys.stderr)
    if a.check and failed:
        sys.exit(1)


if __name__ == "__main__":
    main()
