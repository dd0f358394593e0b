#!/usr/bin/env bash
# Sets up (packages + build), then runs every test through ctest and prints a summary line.
#   scripts/test.sh          the Release build in $HYPERFIT_BUILD_DIR (default build/)
#   scripts/test.sh asan     AddressSanitizer + UndefinedBehaviorSanitizer build in build-asan/
#                            (RelWithDebInfo, no benchmarks; the install-consumer test is skipped:
#                            a consumer would need the sanitizer runtimes too)
set -euo pipefail
cd "$(dirname "$0")/.."
mode=${1:-release}
ctest_args=()
case $mode in
  release) ;;
  asan)
    export HYPERFIT_BUILD_DIR=${HYPERFIT_ASAN_BUILD_DIR:-build-asan}
    export HYPERFIT_CMAKE_ARGS="-DCMAKE_BUILD_TYPE=RelWithDebInfo -DHYPERFIT_SANITIZE=ON -DHYPERFIT_BUILD_BENCH=OFF"
    # any sanitizer report fails the test it happens in
    export ASAN_OPTIONS=${ASAN_OPTIONS:-detect_leaks=1:abort_on_error=1:strict_string_checks=1}
    export UBSAN_OPTIONS=${UBSAN_OPTIONS:-print_stacktrace=1:halt_on_error=1}
    ctest_args=(-E "^install_consumer$")
    ;;
  *) echo "usage: scripts/test.sh [release|asan]" >&2; exit 2 ;;
esac
scripts/setup.sh
build=${HYPERFIT_BUILD_DIR:-build}
cd "$build"
set +e
ctest -j"$(nproc)" --output-on-failure --timeout 900 "${ctest_args[@]}" > ctest.log 2>&1
rc=$?
set -e
grep -E "Failed|\*\*\*" ctest.log | grep -v "^0 tests failed" || true
total=$(grep -oE "[0-9]+ tests failed out of [0-9]+" ctest.log | grep -oE "[0-9]+$" || echo 0)
failed=$(grep -oE "[0-9]+ tests failed" ctest.log | grep -oE "^[0-9]+" || echo 0)
tail -n 3 ctest.log
echo "$mode: $((total - failed)) passed, $failed failed"
exit $rc
