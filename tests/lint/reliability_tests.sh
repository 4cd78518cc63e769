#!/usr/bin/env bash
# Every row of docs/reliability.md's tables of faults and cases names a test that ctest runs, and
# every test it names exists, so the tables CI is said to run are run (CI runs the whole of
# ctest). Usage: reliability_tests.sh DOC BUILD_DIR. Checked:
#   a table whose header ends in "| test |": each row's last cell names at least one test, as
#   `Suite.Name`, `Instance/Suite.Name/Param`, `Suite.*` or `.../Param` (the row's previous name
#   with its last part replaced); each name must match a ctest name (glob, parameter suffixes
#   and instance prefixes allowed);
#   the bad-config table ("| # | case |"): each case is Table/BadConfigTest.<test>/<case>.
# Prints every problem and exits 1 when there is one.
set -euo pipefail
doc=$1
build=$2
mapfile -t names < <(ctest --test-dir "$build" -N | sed -n 's/^ *Test *#[0-9]*: \([^ ]*\).*/\1/p')
if ((${#names[@]} == 0)); then
  echo "no ctest names in $build"
  exit 1
fi

exists() {  # A ctest name matching $1 (glob), with or without a prefix and a suffix.
  local pattern=$1 n
  for n in "${names[@]}"; do
    # shellcheck disable=SC2053  # The pattern is a glob on purpose.
    if [[ $n == $pattern || $n == */$pattern || $n == $pattern/* || $n == */$pattern/* ]]; then
      return 0
    fi
  done
  return 1
}

problems=0
in_test_table=0
in_bad_config=0
bad_config_test=""
line_number=0
while IFS= read -r line; do
  line_number=$((line_number + 1))
  if [[ $line != \|* ]]; then
    in_test_table=0
    in_bad_config=0
    continue
  fi
  if [[ $line =~ ^\|.*\|\ test\ \|$ ]]; then
    in_test_table=1
    continue
  fi
  if [[ $line == '| # | case |'* ]]; then
    in_bad_config=1
    bad_config_test=$(grep -o 'Table/BadConfigTest\.[A-Za-z]*' "$doc" | head -1)
    continue
  fi
  [[ $line =~ ^\|[-|]+\|$ ]] && continue
  if ((in_bad_config)); then
    case_name=$(awk -F'|' '{gsub(/ /, "", $3); print $3}' <<<"$line")
    if ! exists "$bad_config_test/$case_name"; then
      echo "$doc:$line_number: bad-config case $case_name: no test $bad_config_test/$case_name"
      problems=$((problems + 1))
    fi
    continue
  fi
  ((in_test_table)) || continue
  cell=${line%|}
  cell=${cell##*|}
  found=0
  previous=""
  while IFS= read -r token; do
    [[ -z $token ]] && continue
    if [[ $token == .../* ]]; then
      [[ -z $previous ]] && continue
      token="${previous%/*}/${token#.../}"
    fi
    [[ $token =~ ^[A-Za-z0-9_/]+\.[A-Za-z0-9_*/]+$ ]] || continue
    [[ $token == */* || $token =~ ^[A-Z] ]] || continue
    previous=$token
    if exists "$token"; then
      found=1
    else
      echo "$doc:$line_number: no ctest test matches $token"
      problems=$((problems + 1))
    fi
  done < <(grep -o '`[^`]*`' <<<"$cell" | tr -d '`')
  if ((found == 0)); then
    echo "$doc:$line_number: the row names no test: ${line:0:100}"
    problems=$((problems + 1))
  fi
done <"$doc"
if ((problems > 0)); then
  echo "$problems problem(s)"
  exit 1
fi
echo "every row names a ctest test, every test named exists (${#names[@]} tests)"
