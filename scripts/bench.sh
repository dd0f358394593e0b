#!/usr/bin/env bash
# Builds hyperfit_bench (packages via scripts/setup.sh, then only that target), runs it with JSON
# output, profiles the 24-joint k = 2 solve with perf when it is available, and writes
# docs/performance.md from the JSON (scripts/bench_report.py). Several minutes on a 2-core machine
# once built.
# HYPERFIT_BUILD_DIR is the build directory (default build); HYPERFIT_BENCH_ARGS adds arguments
# (e.g. --benchmark_filter=scheme/); then the document is written to $build/performance.md
# instead, so a partial run never replaces docs/performance.md.
#
# scripts/bench.sh --baseline COMMIT [ROUNDS]
#   builds COMMIT's hyperfit_bench in a git worktree (build-baseline/<commit>/src, built in
#   build-baseline/<commit>/build; both reused when they exist) and the current one, runs the
#   k = 2 paper-curve solves (HYPERFIT_BASELINE_FILTER) of both binaries interleaved, ROUNDS
#   rounds (default 5), and writes the median real times and their ratio to $build/baseline.md
#   (scripts/bench_baseline.py), the whole-body method's also beside the baseline's modular one.
#   docs/performance.md is not touched.
set -euo pipefail
cd "$(dirname "$0")/.."
start=$(date +%s)
build=${HYPERFIT_BUILD_DIR:-build}
jobs=${HYPERFIT_BUILD_JOBS:-$(nproc)}

# configures (once) and builds the bench target only, from source dir $1 into $2
build_bench() {
  local src=$1 dir=$2
  mkdir -p "$dir"
  if [ ! -f "$dir/CMakeCache.txt" ]; then
    cmake -S "$src" -B "$dir" -DCMAKE_BUILD_TYPE=Release ${HYPERFIT_CMAKE_ARGS:-} >"$dir/configure.log" 2>&1 || {
      tail -n 30 "$dir/configure.log" >&2; echo "bench: configure of $src failed" >&2; exit 1; }
  fi
  if ! cmake --build "$dir" --target hyperfit_bench -j"$jobs" >"$dir/build.log" 2>&1; then
    grep -E "error|Error" "$dir/build.log" | head -n 40 >&2
    echo "bench: build failed (see $dir/build.log)" >&2
    exit 1
  fi
  grep -E "warning:" "$dir/build.log" | head -n 20 || true
}

HYPERFIT_SETUP_PACKAGES_ONLY=1 scripts/setup.sh

if [ "${1:-}" = "--baseline" ]; then
  [ $# -ge 2 ] || { echo "usage: scripts/bench.sh --baseline COMMIT [ROUNDS]" >&2; exit 2; }
  sha=$(git rev-parse --verify --quiet "$2^{commit}") || { echo "bench: no commit $2" >&2; exit 2; }
  rounds=${3:-5}
  short=${sha:0:10}
  # one directory per baseline commit: an existing worktree is reused, never checked out again
  base_root="build-baseline/$short"
  wt="$base_root/src"
  if [ ! -e "$wt/.git" ]; then
    mkdir -p "$base_root"
    # --force: the path may still be registered from a worktree whose files were deleted
    git worktree add --force --detach "$wt" "$sha" >/dev/null
  fi
  [ "$(git -C "$wt" rev-parse HEAD)" = "$sha" ] || { echo "bench: $wt is not at $sha" >&2; exit 1; }
  echo "bench: building baseline $short in $base_root/build"
  build_bench "$wt" "$base_root/build"
  echo "bench: building current in $build"
  build_bench . "$build"
  cur_bin="$build/hyperfit_bench"
  base_bin="$base_root/build/hyperfit_bench"
  filter=${HYPERFIT_BASELINE_FILTER:-'^scheme/(2|3)d/(modular|wholebody)_(serial|parallel)/k:2/'}
  out_dir="$build/baseline"
  rm -rf "$out_dir"
  mkdir -p "$out_dir"
  uptime > "$out_dir/load.txt"
  for r in $(seq 1 "$rounds"); do
    # alternate which binary goes first, so a drift in the machine's load hits both alike
    if [ $((r % 2)) = 1 ]; then order="current baseline"; else order="baseline current"; fi
    for which in $order; do
      bin=$cur_bin
      [ "$which" = baseline ] && bin=$base_bin
      echo "bench: round $r/$rounds, $which"
      "$bin" --benchmark_filter="$filter" --benchmark_min_time=0.3 \
        --benchmark_out="$out_dir/$which-$r.json" --benchmark_out_format=json >/dev/null 2>"$out_dir/$which-$r.log"
    done
  done
  uptime >> "$out_dir/load.txt"
  python3 scripts/bench_baseline.py --current "$out_dir"/current-*.json --baseline "$out_dir"/baseline-*.json \
    --current-label "$(git rev-parse --short HEAD) + work tree" --baseline-label "$short" \
    --load "$out_dir/load.txt" --pair wholebody=modular > "$build/baseline.md.tmp"
  mv "$build/baseline.md.tmp" "$build/baseline.md"
  cat "$build/baseline.md"
  echo "bench: wrote $build/baseline.md in $(( $(date +%s) - start )) s"
  exit 0
fi

build_bench . "$build"
bin="$build/hyperfit_bench"
json="$build/bench.json"
# min_time 0.5 s per case; the slow cases (k = 3, 4; 192 and 384 joints) set their own. Three
# repetitions of every case in random order, of which the report takes the median: the shared
# machine's bursts of load (twice as slow for a minute) then spoil one repetition, not a table
"$bin" --benchmark_min_time=0.5 --benchmark_repetitions=3 --benchmark_enable_random_interleaving=true \
  --benchmark_out="$json" --benchmark_out_format=json \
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
