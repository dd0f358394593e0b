#!/usr/bin/env bash
# Sets up, then runs the main job headless: every shipped scenario (or the ones named, by file
# or by name), writing renders/<scenario>/, then the gallery a browser opens, renders/index.html
# and renders/<scenario>/index.html (scripts/gallery.py, from every summary). A rerun rewrites the
# committed files (summary.json, the PNGs, the pages) byte for byte; the wall times go to
# timing.json, which is not committed.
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
/usr/bin/python3 scripts/gallery.py || status=1
echo "gallery: renders/index.html"
echo "tables from the new summaries: scripts/scenario_table.py (docs/scenarios.md), scripts/moving_table.py (docs/moving.md)"
exit $status
