#!/usr/bin/env bash
# Soak: one simulated hour (by default) of the Bronx River Parkway scenario under continuous
# demand, learned mu, trajectories written, the endpoint on (GET /status at every sample gives
# the simulation time), with the daemon's and SUMO's resident memory and open files sampled from
# /proc while it runs, and every vehicle accounted for against SUMO's own statistics and trip
# records (independent of the daemon's counters).
#
#   tests/soak/run.sh [--duration S] [--interval S] [--out DIR] [--build DIR] [--backend NAME]
#                     [--max-growth-mib M]
#
# Prints the samples' summary and the accounting; exits non-zero when the run fails, a vehicle
# is unaccounted for, the daemon holds more open files at the end than after warm-up, or (with
# --max-growth-mib) its resident memory grew by more than M MiB from warm-up (the first tenth of
# the samples) to the end. ctest runs it as soak.bronx_one_hour; the figures are in
# docs/reliability.md.
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/../.." && pwd)"
duration=3600
interval=1
out=""
build="${MERGEMU_BUILD_DIR:-$root/build}"
backend=libtraci
max_growth_mib=""
while [[ $# -gt 0 ]]; do
  case "$1" in
    --duration) duration="$2"; shift 2 ;;
    --interval) interval="$2"; shift 2 ;;
    --out) out="$2"; shift 2 ;;
    --build) build="$2"; shift 2 ;;
    --backend) backend="$2"; shift 2 ;;
    --max-growth-mib) max_growth_mib="$2"; shift 2 ;;
    -h|--help) sed -n '2,15p' "$0"; exit 0 ;;
    *) echo "soak: unknown argument $1 (see --help)" >&2; exit 2 ;;
  esac
done
binary="$build/mergemu"
[[ -x "$binary" ]] || { echo "soak: $binary not built (run ./setup.sh)" >&2; exit 2; }
out="${out:-$(mktemp -d -t mergemu-soak.XXXXXX)}"
mkdir -p "$out"
out="$(cd "$out" && pwd)"

# The shipped config, with SUMO asked for its statistics and trip records.
python3 - "$root/config/bronx_river_parkway.json" "$out" <<'PY'
import json, os, sys
src, out = sys.argv[1], sys.argv[2]
cfg = json.load(open(src))
gain = cfg["coordinator"]["gain"]
gain["weights"] = os.path.normpath(os.path.join(os.path.dirname(src), gain["weights"]))
cfg["sumo"]["extra_args"] = ["--statistic-output", os.path.join(out, "sumo-statistics.xml"),
                             "--tripinfo-output", os.path.join(out, "sumo-tripinfo.xml")]
json.dump(cfg, open(os.path.join(out, "soak-config.json"), "w"), indent=1)
PY

"$binary" run --config "$out/soak-config.json" --backend "$backend" --duration "$duration" \
  --out "$out/run" --quiet --listen 127.0.0.1:0 2> "$out/stderr.log" &
pid=$!
start=$(date +%s.%N)
port=""
for _ in $(seq 200); do
  port=$(sed -n 's|^mergemu run: listening on http://127.0.0.1:\([0-9]*\)$|\1|p' "$out/stderr.log")
  [[ -n "$port" ]] && break
  kill -0 "$pid" 2>/dev/null || break
  sleep 0.05
done
# The simulation time from GET /status ("" when the daemon does not answer).
sim_time() {
  [[ -n "$port" ]] || return 0
  {
    exec 3<>"/dev/tcp/127.0.0.1/$port" &&
      printf 'GET /status HTTP/1.1\r\nHost: soak\r\nConnection: close\r\n\r\n' >&3 &&
      timeout 2 cat <&3 | grep -o '"time_s":[0-9.e+-]*' | head -n1 | cut -d: -f2
    exec 3<&-
  } 2>/dev/null || true
}
echo "wall_s,sim_s,daemon_rss_kib,daemon_fds,sumo_rss_kib,sumo_fds" > "$out/samples.csv"
rss() { awk '/^VmRSS:/ {print $2}' "/proc/$1/status" 2>/dev/null || echo ""; }
fds() { { ls "/proc/$1/fd" 2>/dev/null || true; } | wc -l; }
while kill -0 "$pid" 2>/dev/null; do
  child=$(pgrep -P "$pid" -x sumo | head -n1 || true)
  now=$(date +%s.%N)
  sim=$(sim_time)
  d_rss=$(rss "$pid"); d_fds=$(fds "$pid")
  s_rss=""; s_fds=""
  if [[ -n "$child" ]]; then s_rss=$(rss "$child"); [[ -z "$s_rss" ]] || s_fds=$(fds "$child"); fi
  if [[ -n "$d_rss" ]]; then
    t=$(awk -v a="$now" -v b="$start" 'BEGIN{printf "%.1f", a-b}')
    echo "$t,$sim,$d_rss,$d_fds,$s_rss,$s_fds" >> "$out/samples.csv"
  fi
  sleep "$interval"
done
set +e
wait "$pid"
rc=$?
set -e
wall=$(awk -v a="$(date +%s.%N)" -v b="$start" 'BEGIN{printf "%.1f", a-b}')

python3 - "$out" "$rc" "$wall" "$max_growth_mib" <<'PY'
import csv, json, os, sys, xml.etree.ElementTree as ET
out, rc, wall = sys.argv[1], int(sys.argv[2]), float(sys.argv[3])
max_growth_mib = float(sys.argv[4]) if sys.argv[4] else None
rows = list(csv.DictReader(open(os.path.join(out, "samples.csv"))))
def col(name):
    return [int(r[name]) for r in rows if r[name]]
sims = [float(r["sim_s"]) for r in rows if r["sim_s"]]
print(f"soak: exit code {rc}, wall {wall:.0f} s, {len(rows)} samples in {out}/samples.csv; "
      f"GET /status answered {len(sims)} of them (simulation time "
      f"{min(sims, default=0):.0f}-{max(sims, default=0):.0f} s)")
checks = {}
for who in ("daemon", "sumo"):
    rss, fds = col(who + "_rss_kib"), col(who + "_fds")
    if len(rss) < 10:
        print(f"  {who}: {len(rss)} samples, too few to judge memory and files (run longer)")
        if max_growth_mib is not None:
            checks[f"{who}: at least 10 samples for the memory check"] = False
        continue
    warm = rss[len(rss) // 10]  # after the first tenth of the run
    if who == "daemon":
        checks["daemon open files at the end <= after warm-up"] = fds[-1] <= fds[len(fds) // 10]
        if max_growth_mib is not None:
            checks[f"daemon RSS growth after warm-up <= {max_growth_mib:g} MiB"] = (
                (rss[-1] - warm) / 1024 <= max_growth_mib)
    print(f"  {who}: RSS start {rss[0] / 1024:.1f} MiB, after warm-up {warm / 1024:.1f} MiB, "
          f"end {rss[-1] / 1024:.1f} MiB, max {max(rss) / 1024:.1f} MiB "
          f"(end - warm-up {(rss[-1] - warm) / 1024:+.1f} MiB); open files min {min(fds)}, max {max(fds)}")
ok = rc == 0
try:
    s = json.load(open(os.path.join(out, "run", "summary.json")))
except (OSError, ValueError) as e:
    print(f"  summary.json unreadable: {e}")
    sys.exit(1)
m = s["metrics"]
stats = ET.parse(os.path.join(out, "sumo-statistics.xml")).getroot().find("vehicles").attrib
trips = sum(1 for _ in ET.parse(os.path.join(out, "sumo-tripinfo.xml")).getroot().iter("tripinfo"))
seen, arrived, vanished = m["vehicles_seen"], m["vehicles_arrived"], m["vanished"]
left_in = seen - arrived - vanished
print(f"  simulated {s['reached_time_s']:.0f} s, complete {s['complete']}; merges {m['merges']}, "
      f"collisions {m['collision_reports']}, teleports {m['teleports']}")
print(f"  daemon: seen {seen} = arrived {arrived} + vanished {vanished} + in the network at the end {left_in}")
print(f"  SUMO:   inserted {stats['inserted']}, trips ended {trips}, running at the end {stats['running']}, "
      f"waiting to enter {stats['waiting']}")
checks["the endpoint answered during the run"] = len(sims) > 0
checks.update({
    "seen == SUMO inserted": seen == int(stats["inserted"]),
    "arrived == SUMO trips ended": arrived == trips,
    "in the network at the end == SUMO running": left_in == int(stats["running"]),
    "per-vehicle records == seen": len(s["vehicles"]) == seen,
    "run complete": bool(s["complete"]),
})
for name, passed in checks.items():
    print(f"  {'ok  ' if passed else 'FAIL'} {name}")
    ok = ok and passed
sys.exit(0 if ok else 1)
PY
