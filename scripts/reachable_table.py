#!/usr/bin/python3
"""The robot-made curves' table (docs/results.md, between its reachable markers), from a
`hyperfit study --reachable --json FILE` report: read with --json, else run here.

usage: scripts/reachable_table.py [--json FILE] [--curves N (20)] [--seed S (1)] [--jobs J (0)]
                                  [--amplitudes A,B,... (10,25,45)] [--binary build/hyperfit]"""
import argparse
import json
import pathlib
import subprocess
import sys
import tempfile

root = pathlib.Path(__file__).resolve().parent.parent
DOC, TAG = root / "docs/results.md", "reachable"


def run_study(a):
    """Runs the study into a temporary file; returns the report."""
    with tempfile.TemporaryDirectory() as tmp:
        out = pathlib.Path(tmp) / "reachable.json"
        cmd = [a.binary, "study", "--reachable", "--curves", str(a.curves), "--seed", str(a.seed),
               "--amplitudes", a.amplitudes, "--jobs", str(a.jobs), "--json", str(out)]
        print(" ".join(cmd), file=sys.stderr)
        subprocess.run(cmd, check=True, stdout=sys.stderr)
        return json.loads(out.read_text())


def table(report):
    """The Markdown table: one row per amplitude and method, in the report's order."""
    s = report["settings"]
    lines = [
        f"{s['curves']} curves per amplitude, seed {s['seed']}, methods in the order the study runs them:",
        "",
        "| amplitude | method | median RMS | p90 RMS | worst RMS | all met | median solve ms |",
        "|---|---|---|---|---|---|---|",
    ]
    for row in report["summary"]:
        rms = row["shape_rms"]
        lines.append(f"| {row['amplitude_deg']:g}° | {row['method']} | {rms['median']:.3f} | {rms['p90']:.3f} | "
                     f"{rms['max']:.3f} | {100 * row['all_met_fraction']:.0f} % | {row['solve_ms']['median']:.1f} |")
    return "\n".join(lines)


def rewrite(doc, text):
    """Replaces what lies between the markers of `doc` by `text`."""
    body = doc.read_text()
    begin, end = f"<!-- {TAG}:begin -->", f"<!-- {TAG}:end -->"
    if begin not in body or end not in body:
        sys.exit(f"{doc}: no {begin} ... {end} markers")
    head, tail = body[: body.index(begin) + len(begin)], body[body.index(end):]
    doc.write_text(head + "\n" + text + "\n" + tail)


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--json", help="a study --reachable report (else the study runs here)")
    ap.add_argument("--curves", type=int, default=20)
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument("--jobs", type=int, default=0)
    ap.add_argument("--amplitudes", default="10,25,45")
    ap.add_argument("--binary", default=str(root / "build/hyperfit"))
    a = ap.parse_args()
    report = json.loads(pathlib.Path(a.json).read_text()) if a.json else run_study(a)
    text = table(report)
    rewrite(DOC, text)
    print(text)


if __name__ == "__main__":
    main()
