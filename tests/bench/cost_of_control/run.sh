#!/usr/bin/env bash
# The cost of control: the same scenario, seed and duration under plain `sumo`, the daemon on
# libsumo, on libtraci and on traci-batched (one TraCI round trip a step), and a Python TraCI
# client doing the daemon's I/O (traci_client.py), each REPEATS times, interleaved so that a
# change of machine load hits every
# case alike; the libtraci daemon and the Python client also pinned to one core (`taskset -c 0`,
# inherited by their sumo); and two references: the daemon's process start-up alone
# (`mergemu --help`) and the libsumo daemon writing trajectories.csv (the cost of outputs).
# Prints a Markdown table (report.py) of medians: wall time, ratio to plain sumo, loop time,
# peak resident memory, and the time per step by part (summary.json; the client's own timers).
# A benchmark, not a test: it asserts nothing about time, but exits non-zero if any run fails.
#
#   bash tests/bench/cost_of_control/run.sh [BUILD_DIR] [DURATION_S]     (defaults: build, 600)
#
# Environment: REPEATS (3), SEED (42), CASES (every case), PYTHON (/usr/bin/python3 when present: a version manager's
# shim in front of python3 can add seconds of start-up), WORK_DIR (a new temporary directory;
# kept, with every run's output, and named at the end), MAIN_FLOW (the main road's Poisson rate
# in veh/s, as `mergemu run --main-flow`; unset: the route file's 0.2): every case runs the route
# file the daemon writes for that rate. demand.sh runs this at several rates and plots the cost
# per vehicle-step against demand.
set -euo pipefail

here=$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)
repo=$(cd "$here/../../.." && pwd)
build=$(cd "${1:-build}" && pwd)
duration=${2:-600}
repeats=${REPEATS:-3}
seed=${SEED:-42}
python=${PYTHON:-}
if [ -z "$python" ]; then
  if [ -x /usr/bin/python3 ]; then python=/usr/bin/python3; else python=$(command -v python3); fi
fi
work=${WORK_DIR:-$(mktemp -d "${TMPDIR:-/tmp}/cost-of-control.XXXXXX")}
mkdir -p "$work"

die() { echo "run.sh: $*" >&2; exit 2; }
[ -x /usr/bin/time ] || die "/usr/bin/time is missing (Debian package: time)"
command -v taskset >/dev/null || die "taskset is missing (Debian package: util-linux)"
command -v sumo >/dev/null || die "sumo is not on PATH (Debian package: sumo)"
mergemu=$build/mergemu
sumocfg=$build/scenarios/bronx_river_parkway/bronx_river_parkway.sumocfg
[ -x "$mergemu" ] || die "$mergemu not found: cmake --build $build --target mergemu"
[ -f "$sumocfg" ] || die "$sumocfg not found: cmake --build $build --target mergemu_scenarios"
case " ${CASES:-bare_libsumo} " in *" bare_libsumo "*)
  [ -x "$build/tests/sumo/sumo_loop_bench" ] ||
    die "$build/tests/sumo/sumo_loop_bench not found (built with the tests)" ;;
esac
export MERGEMU_SCENARIO_DIR=$build/scenarios
export SUMO_HOME=${SUMO_HOME:-/usr/share/sumo}

# sumo's own peak memory in the two-process runs: the daemon (through its config's sumo.binary)
# and the client launch this wrapper, which runs sumo under /usr/bin/time; the file it writes is
# named per run through the environment. The wrapper only waits: it adds no round trip.
wrapper=$work/sumo_timed.sh
cat >"$wrapper" <<'EOF'
#!/bin/sh
exec /usr/bin/time -v -o "${COST_OF_CONTROL_SUMO_TIME:?}" sumo "$@"
EOF
chmod +x "$wrapper"
config=$work/bronx_river_parkway.json
"$python" - "$repo/config/bronx_river_parkway.json" "$config" "$wrapper" <<'EOF'
import json, sys
source, target, wrapper = sys.argv[1:]
with open(source) as f:
    config = json.load(f)
config.setdefault("sumo", {})["binary"] = wrapper
with open(target, "w") as f:
    json.dump(config, f, indent=1)
EOF

# The daemon passes these to sumo (daemon/sumo/src/options.cpp, SumoArguments); plain sumo gets
# the same, with --end standing in for the daemon's duration.
sumo_flags=(--step-length 0.1 --seed "$seed" --step-method.ballistic true
  --collision.mingap-factor 0 --collision.action warn --time-to-teleport 300 --no-step-log true)
demand=()
if [ -n "${MAIN_FLOW:-}" ]; then
  # The daemon's own route file for the rate (a one-step run writes it), so that plain sumo and
  # the Python client drive the same vehicles; a copy of the .sumocfg names it.
  "$mergemu" run --config "$config" --backend libsumo --policy fixed --seed "$seed" --duration 0.1 --quiet \
    --no-trajectories --main-flow "$MAIN_FLOW" --out "$work/demand" >/dev/null 2>&1 ||
    die "mergemu run --main-flow $MAIN_FLOW failed"
  routes=$work/demand/routes.rou.xml
  [ -f "$routes" ] || die "$routes not written"
  "$python" - "$sumocfg" "$work/bronx_river_parkway.sumocfg" "$routes" <<'EOF'
import os, sys, xml.etree.ElementTree as ET
source, target, routes = sys.argv[1:]
tree = ET.parse(source)
here = os.path.dirname(os.path.abspath(source))
inputs = tree.getroot().find("input")
net = inputs.find("net-file")
net.set("value", os.path.join(here, net.get("value")))
inputs.find("route-files").set("value", os.path.abspath(routes))
tree.write(target)
EOF
  sumocfg=$work/bronx_river_parkway.sumocfg
  demand=(--main-flow "$MAIN_FLOW")
fi
daemon=("$mergemu" run --config "$config" --policy fixed --seed "$seed" --duration "$duration"
  --no-trajectories --quiet "${demand[@]}")
client=("$python" "$here/traci_client.py" --sumocfg "$sumocfg" --seed "$seed"
  --duration "$duration" --sumo-binary "$wrapper")
bare=$build/tests/sumo/sumo_loop_bench

# mergemu_start: `mergemu --help`, the daemon's process start-up alone (loading libsumocpp,
# libtracicpp and their ~220 shared libraries), to tell start-up from the loop.
# libsumo_trajectories: the libsumo daemon writing trajectories.csv, the cost of outputs.
# plain_fcd: plain sumo writing its own FCD output (every vehicle every step), the reference for
# libsumo_trajectories. bare_libsumo: tests/sumo/sumo_loop_bench on libsumo, the bare loop (load
# libsumo, step, read every vehicle, one setSpeed each, no controller): what any in-process client
# doing the daemon's I/O costs at least.
# CASES (a space-separated subset, in this order) narrows a run, e.g. CASES="plain libsumo
# traci_batched python" for the hour.
cases=(plain libsumo libtraci traci_batched python libtraci_pinned python_pinned mergemu_start
  libsumo_trajectories plain_fcd bare_libsumo)
if [ -n "${CASES:-}" ]; then read -r -a cases <<<"$CASES"; fi
failed=0

# run_case NAME REPEAT: one run, its outputs in $work/NAME/REPEAT/.
run_case() {
  local name=$1 dir=$work/$1/$2
  mkdir -p "$dir"
  local pin=()
  case $name in *_pinned) pin=(taskset -c 0) ;; esac
  local cmd
  case $name in
    # --duration-log.statistics: sumo prints its own loop time (Performance: Duration), the
    # plain run's counterpart of the clients' loop time.
    plain) cmd=(sumo -c "$sumocfg" "${sumo_flags[@]}" --end "$duration"
      --duration-log.statistics true) ;;
    plain_fcd) cmd=(sumo -c "$sumocfg" "${sumo_flags[@]}" --end "$duration"
      --duration-log.statistics true --fcd-output "$dir/fcd.xml") ;;
    bare_libsumo) cmd=("$bare" libsumo "$sumocfg" "$duration") ;;
    libsumo) cmd=("${daemon[@]}" --backend libsumo --out "$dir/out") ;;
    libsumo_trajectories)
      cmd=("$mergemu" run --config "$config" --policy fixed --seed "$seed"
        --duration "$duration" --quiet --backend libsumo --out "$dir/out" "${demand[@]}") ;;
    libtraci*) cmd=("${daemon[@]}" --backend libtraci --out "$dir/out") ;;
    traci_batched) cmd=("${daemon[@]}" --backend traci-batched --out "$dir/out") ;;
    python*) cmd=("${client[@]}" --json "$dir/client.json") ;;
    mergemu_start) cmd=("$mergemu" --help) ;;
  esac
  printf '%s\n' "${pin[*]} ${cmd[*]}" >"$dir/command"
  local rc=0
  COST_OF_CONTROL_SUMO_TIME=$dir/sumo_time.txt \
    "${pin[@]}" /usr/bin/time -v -o "$dir/time.txt" "${cmd[@]}" \
    >"$dir/stdout" 2>"$dir/stderr" || rc=$?
  if [ "$rc" -ne 0 ]; then
    failed=1
    echo "exit $rc" >"$dir/failed"
    echo "run.sh: $name run $2 failed (exit $rc): $(tail -n 3 "$dir/stderr" | tr '\n' ' ')" >&2
  elif [ -f "$dir/out/summary.json" ] &&
    ! grep -q '"complete": true' "$dir/out/summary.json"; then
    failed=1
    echo "incomplete" >"$dir/failed"
    echo "run.sh: $name run $2 is marked incomplete in $dir/out/summary.json" >&2
  fi
  echo "  $name #$2: $(grep 'Elapsed' "$dir/time.txt" 2>/dev/null | awk '{print $NF}') s" >&2
}

load_before=$(cut -d' ' -f1-3 /proc/loadavg)
echo "run.sh: $repeats x ${#cases[@]} runs of ${duration} s simulated, seed $seed, into $work" >&2
for ((r = 1; r <= repeats; ++r)); do
  for name in "${cases[@]}"; do run_case "$name" "$r"; done
done
load_after=$(cut -d' ' -f1-3 /proc/loadavg)

"$python" "$here/report.py" --work "$work" --repeats "$repeats" --duration "$duration" \
  --seed "$seed" --load-before "$load_before" --load-after "$load_after" \
  --python "$python" --main-flow "${MAIN_FLOW:-0.2}" --json "$work/report.json" \
  --cases "${cases[@]}" || failed=1
echo "run.sh: every run's command and output are in $work" >&2
exit "$failed"
