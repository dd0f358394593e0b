#!/usr/bin/env python3
"""Median real time per benchmark of two hyperfit_bench binaries run interleaved
(scripts/bench.sh --baseline COMMIT), as a markdown table: current, baseline, current / baseline.

Usage: bench_baseline.py --current A1.json A2.json ... --baseline B1.json B2.json ...
                         [--current-label L] [--baseline-label L] [--load LOAD.txt]
                         [--pair CURRENT=BASELINE ...]

--pair wholebody=modular also sets each current benchmark whose name has /wholebody_ beside the
baseline's of the same name with /modular_: the new default method against the old one.

Each JSON is one round of one binary (Google Benchmark --benchmark_out). No packages beyond the
standard library.
"""
import argparse
import json
import re
import statistics

UNIT = {"ns": 1e-9, "us": 1e-6, "ms": 1e-3, "s": 1.0}


def times(paths):
    """name -> list of real times (s per iteration), one per round; also the CPU times."""
    real, cpu = {}, {}
    for path in paths:
        with open(path) as f:
            data = json.load(f)
        for b in data["benchmarks"]:
            if b.get("run_type", "iteration") != "iteration" or b.get("error_occurred"):
                continue
            name = re.sub(r"/(real_time|min_time:[0-9.]+s?|iterations:[0-9]+)", "", b["name"])
            u = UNIT[b.get("time_unit", "ns")]
            real.setdefault(name, []).append(b["real_time"] * u)
            cpu.setdefault(name, []).append(b["cpu_time"] * u)
    return real, cpu


def us(x):
    return "n/a" if x is None else (f"{x * 1e6:.0f}" if x * 1e6 >= 100 else f"{x * 1e6:.3g}")


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--current", nargs="+", required=True)
    ap.add_argument("--baseline", nargs="+", required=True)
    ap.add_argument("--current-label", default="current")
    ap.add_argument("--baseline-label", default="baseline")
    ap.add_argument("--load", help="uptime before and after the run")
    ap.add_argument("--pair", action="append", default=[], metavar="CURRENT=BASELINE",
                    help="also compare current /CURRENT_ benchmarks with the baseline's /BASELINE_ ones")
    args = ap.parse_args()
    cur, cur_cpu = times(args.current)
    base, base_cpu = times(args.baseline)
    med = lambda d, n: statistics.median(d[n]) if d.get(n) else None  # noqa: E731
    out = []
    w = out.append
    w(f"# Current ({args.current_label}) vs baseline ({args.baseline_label})")
    w("")
    w(f"Median over {len(args.current)} interleaved rounds of each binary (the two alternate, which one "
      "goes first alternates too); real (wall) time per solve in microseconds, and the spread "
      "(min..max over the rounds). Ratio = current / baseline: below 1 the current code is faster.")
    if args.load:
        with open(args.load) as f:
            loads = [ln.strip() for ln in f if ln.strip()]
        w("")
        w("Load: " + " / ".join(re.sub(r".*load average: ", "", ln) for ln in loads) + " (before / after)")
    w("")
    w("| benchmark | current us | current min..max | baseline us | baseline min..max | current / baseline "
      "| CPU current / baseline |")
    w("|---|---|---|---|---|---|---|")
    for n in sorted(set(cur) | set(base)):
        c, b = med(cur, n), med(base, n)
        cc, bc = med(cur_cpu, n), med(base_cpu, n)
        spread = lambda d: f"{us(min(d[n]))}..{us(max(d[n]))}" if d.get(n) else "n/a"  # noqa: E731
        ratio = f"{c / b:.3g}" if c is not None and b else "n/a"
        cratio = f"{cc / bc:.3g}" if cc is not None and bc else "n/a"
        w(f"| {n} | {us(c)} | {spread(cur)} | {us(b)} | {spread(base)} | {ratio} | {cratio} |")
    for pair in args.pair:
        new, old = pair.split("=", 1)
        rows = []
        for n in sorted(cur):
            if f"/{new}_" not in n:
                continue
            o = n.replace(f"/{new}_", f"/{old}_")
            c, b = med(cur, n), med(base, o)
            ratio = f"{c / b:.3g}" if c is not None and b else "n/a"
            rows.append(f"| {n} | {us(c)} | {o} | {us(b)} | {ratio} |")
        if rows:
            w("")
            w(f"The current {new} method against the baseline's {old} (median real time):")
            w("")
            w(f"| current benchmark | current us | baseline benchmark | baseline us | current / baseline |")
            w("|---|---|---|---|---|")
            out.extend(rows)
    # speed-up of the parallel solve over the serial one, per binary
    rows = []
    for n in sorted(cur):
        if "/modular_serial/" not in n:
            continue
        p = n.replace("/modular_serial/", "/modular_parallel/")
        su = lambda d: f"{med(d, n) / med(d, p):.3g}" if d.get(n) and d.get(p) else "n/a"  # noqa: E731
        rows.append(f"| {n.replace('/modular_serial', '')} | {su(cur)} | {su(base)} |")
    if rows:
        w("")
        w("Parallel speed-up (median serial / median parallel real time):")
        w("")
        w("| benchmark | current | baseline |")
        w("|---|---|---|")
        out.extend(rows)
    print("\n".join(out))


if __name__ == "__main__":
    main()
