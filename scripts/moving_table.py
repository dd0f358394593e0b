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
        f"| {s['scenario']} | {s['motion']} | {c['rate_hz']:g} Hz, {c['ticks']} | "
        f"{100 * c['all_met_ticks'] / c['ticks']:.1f} % | {c['rechosen']} | {c['overruns']} | "
        f"{med('solve_seconds') * 1e3:.2f} / {worst('solve_seconds') * 1e3:.0f} | "
        f"{med('kin_shape_rms'):.3f} / {worst('kin_shape_max'):.2f} | "
        f"{med('shape_rms'):.3f} / {worst('shape_max'):.2f} | "
        f"{worst('kin_tip_error'):.1e} | {lag.get('seconds', float('nan')):.3f} |")
table = "\n".join([
    "| scenario | motion | rate, ticks | ticks with every junction met | rechosen | overruns | "
    "solve ms (median / worst) | kinematic shape RMS median / worst max | simulated shape RMS median / worst max | "
    "worst kinematic tip error | tracking lag (s) |",
    "|---|---|---|---|---|---|---|---|---|---|---|",
] + rows)
for doc, tag in ((root / "docs/moving.md", "moving"),):
    text = doc.read_text()
    begin, end = f"<!-- {tag}:begin -->", f"<!-- {tag}:end -->"
    if begin not in text:
        sys.exit(f"{doc}: no {begin} marker")
    head = text[: text.index(begin) + len(begin)]
    tail = text[text.index(end):]
    note = ("\nFrom `renders/*/summary.json` and `renders/*/timing.json` (`scripts/run.sh`, then "
            "`scripts/moving_table.py`); overruns and solve times are wall times on a shared 2-core machine "
            "(`timing.json`, not committed); shapes are link-end distances to the current curve.\n\n")
    doc.write_text(head + note + table + "\n" + tail)
print(table)
