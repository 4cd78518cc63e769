#!/usr/bin/env bash
# Fails when a function in daemon/ or net/ (or the PATHs given) has more than 100 lines, as clang-tidy's
# readability-function-size counts them (LineThreshold 100, counted from the line of the opening
# brace to that of the closing one, blank lines and comments included). Functions defined in
# headers are checked through the sources that include them.
#   function_size.sh BUILD_DIR [PATH...] every .cpp under the PATHs (folders or files of the
#                                        source tree; default: daemon net) of the compile
#                                        database BUILD_DIR/compile_commands.json, and the
#                                        headers under them
#   function_size.sh - FILE...           the given files alone, compiled as plain C++20
#                                        (no database; the self-test's fixture)
# MERGEMU_CLANG_TIDY names the clang-tidy binary (default: clang-tidy-14, else clang-tidy).
set -euo pipefail
source_dir=$(cd "$(dirname "${BASH_SOURCE[0]}")/../.." && pwd)
[ $# -ge 1 ] || { echo "usage: $0 BUILD_DIR [PATH...] | - FILE..." >&2; exit 2; }
build_dir=$1
shift
paths=(daemon net)
if [ "$build_dir" != - ] && [ $# -ge 1 ]; then paths=("$@"); fi
# The headers checked: those under the same paths.
header_filter="$source_dir/($(IFS='|'; echo "${paths[*]%/}"))/"

tidy=${MERGEMU_CLANG_TIDY:-}
if [ -z "$tidy" ]; then
  for candidate in clang-tidy-14 clang-tidy; do
    if command -v "$candidate" >/dev/null; then tidy=$candidate; break; fi
  done
fi
[ -n "$tidy" ] || { echo "function_size: clang-tidy not found (setup.sh installs clang-tidy-14)" >&2; exit 1; }

checks=(--quiet "--checks=-*,readability-function-size"
  "--config={CheckOptions: [{key: readability-function-size.LineThreshold, value: 100}]}"
  "--warnings-as-errors=*" "--header-filter=$header_filter")
log=$(mktemp)
trap 'rm -f "$log"' EXIT
status=0
if [ "$build_dir" = - ]; then
  [ $# -ge 1 ] || { echo "function_size: no files given" >&2; exit 2; }
  count=$#
  "$tidy" "${checks[@]}" "$@" -- -std=c++20 >"$log" 2>&1 || status=$?
else
  [ -f "$build_dir/compile_commands.json" ] ||
    { echo "function_size: $build_dir/compile_commands.json missing (configure first)" >&2; exit 2; }
  specs=()
  for p in "${paths[@]}"; do
    case "$p" in
      *.cpp) specs+=("$p") ;;
      *) specs+=("${p%/}/*.cpp") ;;
    esac
  done
  mapfile -t files < <(cd "$source_dir" && git ls-files -- "${specs[@]}")
  [ ${#files[@]} -ge 1 ] || { echo "function_size: no sources under ${paths[*]}" >&2; exit 2; }
  count=${#files[@]}
  # GCC's flags that clang does not know are not this check's business.
  (cd "$source_dir" && printf '%s\0' "${files[@]}" |
    xargs -0 -n 4 -P "$(nproc)" "$tidy" "${checks[@]}" -p "$build_dir" \
      --extra-arg=-Wno-unknown-warning-option) >"$log" 2>&1 || status=$?
fi
# A finding ends with the check's name in brackets (a crash dump only quotes it in --checks).
finding='\[readability-function-size[],]'
if [ "$status" -ne 0 ] || grep -q "$finding" "$log"; then
  if grep -q "$finding" "$log"; then
    grep -A1 "$finding" "$log" | grep -v '^--$' >&2
  else
    cat "$log" >&2
  fi
  echo "function_size: a function over 100 lines, or clang-tidy failed ($count files)" >&2
  exit 1
fi
echo "function_size: every function of $count files within 100 lines (${paths[*]})"
