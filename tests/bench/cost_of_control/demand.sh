#!/usr/bin/env bash
# The cost of control against demand: run.sh at each main-road rate of DEMANDS (veh/s; default
# 0.2 0.35 0.5, the Bronx today and two denser levels), then one Markdown table of every case's
# wall time against plain sumo and its loop time per vehicle-step at each rate, and a plot of
# the latter (gnuplot, Debian package gnuplot-nox). A benchmark: it asserts nothing about time.
#
#   bash tests/bench/cost_of_control/demand.sh [BUILD_DIR] [DURATION_S]   (defaults: build, 3600)
#
# Environment: DEMANDS, WORK_DIR (a new temporary directory, kept), and run.sh's REPEATS, SEED,
# CASES, PYTHON. Each rate's own table is in WORK_DIR/flow_<rate>/report.md.
set -euo pipefail
here=$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)
build=${1:-build}
duration=${2:-3600}
demands=${DEMANDS:-0.2 0.35 0.5}
work=${WORK_DIR:-$(mktemp -d "${TMPDIR:-/tmp}/cost-of-demand.XXXXXX")}
mkdir -p "$work"
command -v gnuplot >/dev/null || { echo "demand.sh: gnuplot is missing (Debian package gnuplot-nox)" >&2; exit 2; }
failed=0
for d in $demands; do
  echo "demand.sh: main road at $d veh/s" >&2
  MAIN_FLOW=$d WORK_DIR=$work/flow_$d bash "$here/run.sh" "$build" "$duration" \
    >"$work/flow_$d.md" || failed=1
  cp "$work/flow_$d.md" "$work/flow_$d/report.md"
done
python3 - "$work" $demands <<'PYEOF'
import json, os, sys
work, demands = sys.argv[1], sys.argv[2:]
reports = {d: json.load(open(os.path.join(work, "flow_" + d, "report.json"))) for d in demands}
cases = [c for c in next(iter(reports.values()))["cases"]]
head = "| run | " + " | ".join("%s veh/s: x plain sumo, us per vehicle-step" % d for d in demands) + " |"
print(head)
print("|" + " --- |" * (len(demands) + 1))
for c in cases:
    cells = []
    for d in demands:
        r = reports[d]["cases"].get(c)
        plain = reports[d]["cases"].get("plain")
        if r is None:
            cells.append("failed")
            continue
        ratio = "%.2f" % (r["wall_s"] / plain["wall_s"]) if plain else "n/a"
        us = "%.2f" % r["us_per_vehicle_step"] if "us_per_vehicle_step" in r else "n/a"
        cells.append("%s, %s" % (ratio, us))
    print("| %s | %s |" % (c, " | ".join(cells)))
with open(os.path.join(work, "cost_per_vehicle_step.dat"), "w") as f:
    f.write("# main_flow_vps " + " ".join(cases) + "\n")
    for d in demands:
        row = [reports[d]["cases"].get(c, {}).get("us_per_vehicle_step", float("nan")) for c in cases]
        f.write(d + " " + " ".join("%.4f" % x for x in row) + "\n")
with open(os.path.join(work, "plot.gp"), "w") as f:
    f.write('set terminal pngcairo size 900,560\nset output "%s"\n' % os.path.join(work, "cost_per_vehicle_step.png"))
    f.write('set title "Loop time per vehicle-step against main-road demand (Bronx, %g s)"\n'
            % next(iter(reports.values()))["duration_s"])
    f.write('set xlabel "main-road demand (veh/s)"\nset ylabel "loop time per vehicle-step (us)"\n')
    f.write('set termoption noenhanced\nset logscale y\nset yrange [0.5:100]\n'
            'set key outside right\nset grid\n')
    f.write("plot " + ", ".join('"%s" using 1:%d with linespoints title "%s"'
                                % (os.path.join(work, "cost_per_vehicle_step.dat"), k + 2, c)
                                for k, c in enumerate(cases)) + "\n")
PYEOF
gnuplot "$work/plot.gp" || failed=1
echo "demand.sh: tables in $work/flow_*/report.md, plot $work/cost_per_vehicle_step.png" >&2
exit "$failed"
