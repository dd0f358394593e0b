#!/usr/bin/env bash
# Sets up, then runs the main job headless: every shipped scenario (or the ones named, by file
# or by name), writing renders/<scenario>/. A rerun rewrites the committed files (summary.json,
# the PNGs) byte for byte; the wall times go to timing.json, which is not committed.
set -euo pipefail
cd "$(dirname "$0")/.."
scripts/setup.sh
build=${HYPERFIT_BUILD_DIR:-build}
if [ $# -eq 0 ]; then
  set -- scenarios/*.yaml
fi
status=0
for s in "$@"; do
  [ -f "$s" ] || s="scenarios/$s.yaml"
  echo "== $s"
  if ! "$build/hyperfit" run "$s"; then status=1; fi
done
echo "tables from the new summaries: scripts/scenario_table.py (docs/scenarios.md), scripts/moving_table.py (docs/moving.md)"
exit $status
