#!/usr/bin/env bash
# Builds the libFuzzer targets (clang++, -DMERGEMU_FUZZ=ON) if needed and runs each for a
# bounded time on a copy of its seed corpus; prints per target the executions and exec/s of
# libFuzzer's final line. Exits non-zero when a target crashes, leaks or breaks a property; the
# crashing input is kept in the build directory (crash-*) and its name printed.
#   tests/fuzz/run.sh [SECONDS]   seconds per target (default 60)
#   MERGEMU_FUZZ_BUILD_DIR        build directory (default: build-fuzz)
#   MERGEMU_FUZZ_TARGETS          targets to run (default: fuzz_config fuzz_weights fuzz_request)
set -euo pipefail
cd "$(dirname "${BASH_SOURCE[0]}")/../.."

seconds=${1:-60}
build_dir=${MERGEMU_FUZZ_BUILD_DIR:-build-fuzz}
targets=${MERGEMU_FUZZ_TARGETS:-fuzz_config fuzz_weights fuzz_request}
cxx=$(command -v clang++ || command -v clang++-14 || true)
if [ -z "$cxx" ]; then
  echo "fuzz: clang++ not found (Debian: clang-14 libclang-rt-14-dev; ./setup.sh --fuzz)" >&2
  exit 1
fi

if [ ! -f "$build_dir/CMakeCache.txt" ]; then
  # Asserts stay on (no NDEBUG): an Eigen or standard-library assertion is a finding too.
  cmake -S . -B "$build_dir" -DCMAKE_CXX_COMPILER="$cxx" -DMERGEMU_FUZZ=ON \
    -DCMAKE_BUILD_TYPE=RelWithDebInfo -DCMAKE_CXX_FLAGS_RELWITHDEBINFO="-O1 -g" \
    -DMERGEMU_BUILD_TESTS=OFF -DMERGEMU_BUILD_BENCHMARKS=OFF >/dev/null
fi
# shellcheck disable=SC2086  # targets is a list.
cmake --build "$build_dir" -j "$(nproc)" --target $targets

status=0
for target in $targets; do
  corpus=$(mktemp -d)
  cp tests/fuzz/corpus/"${target#fuzz_}"/* "$corpus"/
  bin="$(cd "$build_dir" && pwd)/tests/fuzz/$target"
  log="$build_dir/$target.log"
  # Inputs found crashing before (tests/fuzz/regressions/<name>/) are replayed first.
  regressions=tests/fuzz/regressions/"${target#fuzz_}"
  if [ -d "$regressions" ] && ! "$bin" "$regressions"/* >"$log" 2>&1; then
    echo "fuzz: $target fails on a regression input (see $log)" >&2
    status=1
    rm -rf "$corpus"
    continue
  fi
  set +e
  (cd "$build_dir" && "$bin" -max_total_time="$seconds" -max_len=16384 -timeout=10 \
    -rss_limit_mb=2048 -print_final_stats=1 "$corpus" >"$target.log" 2>&1)
  rc=$?
  set -e
  rm -rf "$corpus"
  # libFuzzer's last status line: "#123456 DONE cov: ... exec/s: 2057 rss: 61Mb".
  final=$(grep -E '^#[0-9]+' "$log" | tail -1 || true)
  execs=$(grep -E '^stat::number_of_executed_units:' "$log" | awk '{print $2}' || true)
  rate=$(grep -E '^stat::average_exec_per_sec:' "$log" | awk '{print $2}' || true)
  if [ "$rc" -eq 0 ]; then
    echo "fuzz: $target ok: ${seconds} s, ${execs:-?} executions, ${rate:-?} exec/s ($final)"
  else
    echo "fuzz: $target FAILED (exit $rc) after ${execs:-?} executions; see $log" >&2
    grep -E 'ERROR: |SUMMARY: |Test unit written to|runtime error' "$log" | head -5 >&2 || true
    status=1
  fi
done
exit "$status"
