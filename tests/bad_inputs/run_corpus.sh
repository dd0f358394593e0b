#!/usr/bin/env bash
# Runs every case of the bad-input corpus against the hyperfit binary: each case is a line of
# cases.txt, "<expected exit code>|<message fragment>|<hyperfit arguments>[|<check>]", run from
# this folder with $OUT naming a fresh output folder that does not exist yet. A case passes when
# the exit code matches and the fragment appears in stderr; a bad-input case (exit 2) must also
# print one line on stderr, nothing on stdout, and leave no $OUT behind; <check>, a shell
# command, must succeed afterwards.
set -u
bin=$1
cd "$(dirname "$0")"
pass=0
fail=0
scratch=$(mktemp -d)
trap 'rm -rf "$scratch"' EXIT
n=0
while IFS='|' read -r code fragment args check; do
  [[ -z "$code" || "$code" == \#* ]] && continue
  n=$((n + 1))
  export OUT="$scratch/out$n"
  # shellcheck disable=SC2086
  eval "\"$bin\" $args" >"$scratch/stdout" 2>"$scratch/stderr"
  rc=$?
  err=$(cat "$scratch/stderr")
  lines=$(grep -c '' "$scratch/stderr" || true)
  why=""
  [[ "$rc" == "$code" ]] || why="exit $rc"
  [[ "$err" == *"$fragment"* ]] || why="$why; no '$fragment' in stderr"
  if [[ "$code" == 2 ]]; then
    [[ "$lines" -le 1 ]] || why="$why; $lines lines on stderr"
    [[ ! -s "$scratch/stdout" ]] || why="$why; output on stdout"
    [[ ! -e "$OUT" ]] || why="$why; left $OUT behind"
  fi
  if [[ -z "$why" && -n "${check:-}" ]]; then
    eval "$check" || why="check failed: $check"
  fi
  if [[ -z "$why" ]]; then
    pass=$((pass + 1))
  else
    fail=$((fail + 1))
    echo "FAIL: $args"
    echo "  expected exit $code and '$fragment': $why"
    echo "  stderr: $err"
  fi
done < cases.txt
echo "$pass passed, $fail failed"
[[ $fail -eq 0 ]]
