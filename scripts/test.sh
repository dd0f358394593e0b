#!/usr/bin/env bash
# Sets up (packages + build), then runs every test through ctest and prints a summary line.
set -euo pipefail
cd "$(dirname "$0")/.."
scripts/setup.sh
build=${HYPERFIT_BUILD_DIR:-build}
cd "$build"
set +e
ctest -j"$(nproc)" --output-on-failure --timeout 900 > ctest.log 2>&1
rc=$?
set -e
grep -E "Failed|\*\*\*" ctest.log | grep -v "^0 tests failed" || true
total=$(grep -oE "[0-9]+ tests failed out of [0-9]+" ctest.log | grep -oE "[0-9]+$" || echo 0)
failed=$(grep -oE "[0-9]+ tests failed" ctest.log | grep -oE "^[0-9]+" || echo 0)
tail -n 3 ctest.log
echo "$((total - failed)) passed, $failed failed"
exit $rc
