#!/usr/bin/env bash
# Builds the libFuzzer targets (clang-14, AddressSanitizer + UndefinedBehaviorSanitizer) into
# build-fuzz/ and runs each for a bounded time: scripts/fuzz.sh [seconds per target, default 600]
# [target...]  (targets: scenario solve). Seeds: the scenarios, the bad-input corpus and the
# kept crash inputs (tests/fuzz/regress/); new corpus entries go to build-fuzz/corpus/<target>,
# crash inputs to build-fuzz/artifacts/<target>/. Exits 1 if a target found a crash: keep its
# input in tests/fuzz/regress/<target>/ (ctest replays it) and fix the bug.
set -euo pipefail
cd "$(dirname "$0")/.."
seconds=${1:-600}
shift || true
targets=("$@")
[ ${#targets[@]} -eq 0 ] && targets=(scenario solve)

HYPERFIT_FUZZ_PACKAGES=1 HYPERFIT_SETUP_PACKAGES_ONLY=1 scripts/setup.sh
build=${HYPERFIT_FUZZ_BUILD_DIR:-build-fuzz}
if [ ! -f "$build/CMakeCache.txt" ]; then
  CC=clang-14 CXX=clang++-14 cmake -S . -B "$build" -DCMAKE_BUILD_TYPE=RelWithDebInfo -DHYPERFIT_FUZZ=ON \
    -DHYPERFIT_SANITIZE=ON -DHYPERFIT_BUILD_RENDER=OFF -DHYPERFIT_BUILD_BENCH=OFF >/dev/null
fi
fuzzers=()
for t in "${targets[@]}"; do fuzzers+=("${t}_fuzzer"); done
nice cmake --build "$build" -j"$(nproc)" --target "${fuzzers[@]}" > "$build/build.log" 2>&1 ||
  { grep -E "error" "$build/build.log" | head -n 40 >&2; echo "fuzz: build failed (see $build/build.log)" >&2; exit 1; }

status=0
for t in "${targets[@]}"; do
  corpus="$build/corpus/$t"
  artifacts="$build/artifacts/$t/"
  mkdir -p "$corpus" "$artifacts"
  case $t in
    scenario) seeds=(scenarios tests/bad_inputs/cases tests/fuzz/regress/scenario); opts=(-max_len=4096 -dict=tests/fuzz/scenario.dict) ;;
    solve) seeds=(tests/fuzz/seeds/solve tests/fuzz/regress/solve); opts=(-max_len=512) ;;
    *) echo "fuzz: unknown target $t" >&2; exit 2 ;;
  esac
  echo "fuzz: $t for ${seconds}s ($build/${t}_fuzzer, log $build/fuzz-$t.log)"
  set +e
  nice "$build/${t}_fuzzer" -max_total_time="$seconds" -timeout=60 -rss_limit_mb=4096 -print_final_stats=1 \
    -artifact_prefix="$artifacts" "${opts[@]}" "$corpus" "${seeds[@]}" > "$build/fuzz-$t.log" 2>&1
  rc=$?
  set -e
  grep -E "^#[0-9]+.*(DONE|pulse)|stat::number_of_executed_units|stat::new_units_added|cov:" "$build/fuzz-$t.log" | tail -n 3
  if [ $rc -ne 0 ]; then
    status=1
    echo "fuzz: $t FOUND A CRASH (exit $rc):" >&2
    grep -E "ERROR|SUMMARY|fuzz check failed|runtime error|Test unit written" "$build/fuzz-$t.log" | head -n 10 >&2
  else
    echo "fuzz: $t: no crash in ${seconds}s"
  fi
done
exit $status
