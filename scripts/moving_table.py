#!/usr/bin/env python3
"""The moving scenarios' table (docs/moving.md, between its moving markers),
from the committed renders/<name>/summary.json of every scenario with a curve.motion and, for
the overruns and solve times (wall times, not committed), the timing.json beside it that
scripts/run.sh writes."""
import json
import pathlib
import re
import sys

root = pathlib.Path(__file__).resolve().parent.parent
rows = []
for summary in sorted(root.glob("renders/*/summary.json")):
    s = json.loads(summary.read_text())
    if "motion" not in s:
        continue
    timing = summary.with_name("timing.json")
    if not timing.is_file():
        sys.exit(f"{timing}: missing (wall times are not committed): run scripts/run.sh {s['scenario']} first")
    w = json.loads(timing.read_text())
    c, t = s["control"], dict(s["ticks"], **w["ticks"])
    c = dict(c, overruns=w["control"]["overruns"])
    med = lambda k: t[k]["median"]
    worst = lambda k: t[k]["worst"]
    lag = s.get("tracking_lag") or {}
    rows.append(
        f"| {s['scenario']} | {c['rate_hz']:g} Hz, {c['ticks']} | "
        f"{100 * c['all_met_ticks'] / c['ticks']:.1f} % | {c.get('plans', '-')} | {c.get('cold_on_tick', '-')} | "
        f"{c['overruns']} | {med('solve_seconds') * 1e3:.2f} / {worst('solve_seconds') * 1e3:.1f} | "
        f"{c.get('chatter', float('nan')):.3f} | {c.get('target_speed_max', float('nan')):.2f} / "
        f"{c.get('joint_speed_limit', float('nan')):g} | "
        f"{med('kin_shape_rms'):.3f} / {worst('kin_shape_max'):.2f} | "
        f"{med('shape_rms'):.3f} / {worst('shape_max'):.2f} | "
        f"{med('tip_error'):.4f} / {worst('tip_error'):.3f} | {lag.get('seconds', float('nan')):.3f} |")
table = "\n".join([
    "| scenario | rate, ticks | ticks with every junction met | plans applied | cold on tick | overruns | "
    "tick ms (median / worst) | chatter | target speed max / limit (rad/s) | "
    "kinematic shape RMS median / worst max | simulated shape RMS median / worst max | "
    "simulated tip error median / worst | tracking lag (s) |",
    "|---|---|---|---|---|---|---|---|---|---|---|---|---|",
] + rows)
for doc, tag in ((root / "docs/moving.md", "moving"),):
    text = doc.read_text()
    begin, end = f"<!-- {tag}:begin -->", f"<!-- {tag}:end -->"
    if begin not in text:
        sys.exit(f"{doc}: no {begin} marker")
    head = text[: text.index(begin) + len(begin)]
    tail = text[text.index(end):]
    note = ("\nFrom `renders/*/summary.json` and `renders/*/timing.json` (`scripts/run.sh`, then "
            "`scripts/moving_table.py`); overruns and tick times are wall times on a shared 2-core machine "
            "(`timing.json`, not committed); shapes are link-end distances to the current curve.\n\n")
    doc.write_text(head + note + table + "\n" + tail)
print(table)
