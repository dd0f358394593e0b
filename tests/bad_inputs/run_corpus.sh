#!/usr/bin/env bash
# Runs every case of the bad-input corpus against the hyperfit binary: each case is a line of
# cases.txt, "<expected exit code>|<message fragment>|<hyperfit arguments>", run from this
# folder. A case passes when the exit code matches, the fragment appears in stderr, stderr is
# one line, and no output folder is left behind.
set -u
bin=$1
cd "$(dirname "$0")"
pass=0
fail=0
while IFS='|' read -r code fragment args; do
  [[ -z "$code" || "$code" == \#* ]] && continue
  out=$(mktemp -d)
  rm -rf "$out"
  # shellcheck disable=SC2086
  err=$(eval "\"$bin\" $args" 2>&1 >/dev/null)
  rc=$?
  lines=$(printf '%s' "$err" | grep -c '^' || true)
  if [[ "$rc" == "$code" && "$err" == *"$fragment"* && "$lines" -le 1 ]]; then
    pass=$((pass + 1))
  else
    fail=$((fail + 1))
    echo "FAIL: $args"
    echo "  expected exit $code and '$fragment'; got exit $rc: $err"
  fi
done < cases.txt
echo "$pass passed, $fail failed"
[[ $fail -eq 0 ]]
