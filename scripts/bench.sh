#!/usr/bin/env bash
# Builds (scripts/setup.sh), runs build/hyperfit_bench with JSON output, profiles the 24-joint
# k = 2 solve with perf when it is available, and writes docs/performance.md from the JSON
# (scripts/bench_report.py). About 3 minutes on a 2-core machine once built.
# HYPERFIT_BENCH_ARGS adds arguments (e.g. --benchmark_filter=scheme/); then the document is
# written to $build/performance.md instead, so a partial run never replaces docs/performance.md.
set -euo pipefail
cd "$(dirname "$0")/.."
start=$(date +%s)
scripts/setup.sh
build=${HYPERFIT_BUILD_DIR:-build}
bin="$build/hyperfit_bench"
json="$build/bench.json"
# min_time 0.5 s per case; the slow cases (k = 3, 4; 192 and 384 joints) set their own
"$bin" --benchmark_min_time=0.5 --benchmark_out="$json" --benchmark_out_format=json \
  --benchmark_counters_tabular=false ${HYPERFIT_BENCH_ARGS:-} | tee "$build/bench.txt"

profile=""
if command -v perf >/dev/null 2>&1 && [ -z "${HYPERFIT_BENCH_ARGS:-}" ]; then
  # where one 24-joint k = 2 solve (modular, one thread) spends its time
  if perf record -F 2000 -g -o "$build/perf.data" -- "$bin" --benchmark_filter='^scheme/2d/modular_serial/k:2/' \
       --benchmark_min_time=3 >/dev/null 2>"$build/perf.log"; then
    perf report -i "$build/perf.data" --no-children --percent-limit 1.5 --stdio -g none \
      --sort symbol 2>/dev/null | grep -E "^ +[0-9]" | sed -E 's/ +- +- *$//; s/ +$//' | head -n 25 > "$build/perf.txt" || true
    [ -s "$build/perf.txt" ] && profile="--profile $build/perf.txt"
  fi
fi

out=docs/performance.md
[ -n "${HYPERFIT_BENCH_ARGS:-}" ] && out="$build/performance.md"
python3 scripts/bench_report.py "$json" --command "scripts/bench.sh" --seconds $(( $(date +%s) - start )) \
  $profile > "$out.tmp"
mv "$out.tmp" "$out"
echo "bench: wrote $out in $(( $(date +%s) - start )) s"
