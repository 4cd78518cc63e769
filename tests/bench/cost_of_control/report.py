#!/usr/bin/env python3
"""The Markdown table of run.sh's cost-of-control runs (medians over the repeats).

Reads WORK/<case>/<repeat>/: time.txt (/usr/bin/time -v of the run), sumo_time.txt (of the sumo
child, two-process runs), out/summary.json (daemon) or client.json (Python client). Exits 1 if
a run left no figures.
"""
import argparse
import json
import os
import statistics
import sys

SUMMARY_FORMAT_VERSION = 1  # summary.json as the daemon writes it (config::kSummaryFormatVersion).

LABELS = {
    "plain": "plain `sumo` (no client, `--end`)",
    "libsumo": "`mergemu run --backend libsumo`",
    "libtraci": "`mergemu run --backend libtraci`",
    "traci_batched": "`mergemu run --backend traci-batched`",
    "python": "Python traci client (`traci_client.py`)",
    "libtraci_pinned": "`mergemu run --backend libtraci`, `taskset -c 0`",
    "python_pinned": "Python traci client, `taskset -c 0`",
    "mergemu_start": "`mergemu --help` (the daemon's process start-up alone)",
    "libsumo_trajectories": "`mergemu run --backend libsumo`, writing trajectories.csv",
    "plain_fcd": "plain `sumo`, writing its FCD output",
    "bare_libsumo": "bare libsumo loop (`sumo_loop_bench`: read all, one `setSpeed` each)",
}


def read_time(path):
    """Wall seconds and peak resident KiB from a `/usr/bin/time -v` report, or None."""
    if not os.path.exists(path):
        return None
    wall = rss = None
    with open(path) as f:
        for line in f:
            line = line.strip()
            if line.startswith("Elapsed (wall clock) time"):
                parts = [float(p) for p in line.rsplit(" ", 1)[1].split(":")]
                wall = sum(p * 60 ** k for k, p in enumerate(reversed(parts)))
            elif line.startswith("Maximum resident set size"):
                rss = int(line.rsplit(" ", 1)[1])
    return None if wall is None or rss is None else (wall, rss)


def read_run(directory):
    if os.path.exists(os.path.join(directory, "failed")):  # Written by run.sh.
        return None
    outer = read_time(os.path.join(directory, "time.txt"))
    if outer is None:
        return None
    run = {"wall_s": outer[0], "max_rss_kib": outer[1]}
    sumo = read_time(os.path.join(directory, "sumo_time.txt"))
    if sumo is not None:
        run["sumo_rss_kib"] = sumo[1]
    stdout = os.path.join(directory, "stdout")
    lines = []
    if os.path.exists(stdout):
        with open(stdout) as f:
            lines = [line.strip() for line in f]
        # Plain sumo with --duration-log.statistics: "Performance:" then " Duration: 0.16s".
        for k, line in enumerate(lines[:-1]):
            if line == "Performance:" and lines[k + 1].startswith("Duration:"):
                run["loop_s"] = float(lines[k + 1].split()[1].rstrip("s"))
    if lines and lines[-1].startswith("{") and '"backend"' in lines[-1]:  # sumo_loop_bench.
        bench = json.loads(lines[-1])
        run["loop_s"] = bench["loop_s"]
        run["mean_vehicles"] = bench["mean_vehicles"]
    summary = os.path.join(directory, "out", "summary.json")
    client = os.path.join(directory, "client.json")
    if os.path.exists(summary):
        with open(summary) as f:
            data = json.load(f)
        # The summary format this script reads (docs/daemon.md, summary.json).
        if data.get("format_version") != SUMMARY_FORMAT_VERSION:
            sys.exit("report.py: %s: format_version %r, expected %d"
                     % (summary, data.get("format_version"), SUMMARY_FORMAT_VERSION))
        if not data.get("complete"):
            return None
        run["metrics"] = data["metrics"]
        run["loop_s"] = data["metrics"]["wall_s"]
        # Every vehicle on the road is commanded every step: its steps from entry to last sight.
        dt = data["meta"]["step_length_s"]
        run["vehicle_steps"] = sum(round((v["last_seen"] - v["entered"]) / dt) + 1
                                   for v in data.get("vehicles", []))
    elif os.path.exists(client):
        with open(client) as f:
            run["client"] = json.load(f)
        run["loop_s"] = run["client"]["loop_wall_s"]
    return run


def vehicles_per_step(run, steps):
    """Mean vehicles per step a run drove, or None (plain sumo does not say)."""
    if "vehicle_steps" in run:
        return run["vehicle_steps"] / steps
    if "client" in run:
        return run["client"]["mean_vehicles_per_step"]
    return run.get("mean_vehicles")


def vehicle_step_costs(cases, steps):
    """Per case: the median run's loop time per vehicle-step (us) and its vehicles per step."""
    reference = None
    if "libsumo" in cases:
        reference = vehicles_per_step(median_run(cases["libsumo"]), steps)
    out = {}
    for name, runs in cases.items():
        m = median_run(runs)
        vehicles = vehicles_per_step(m, steps)
        if vehicles is None and name.startswith("plain"):
            vehicles = reference
        if vehicles and m.get("loop_s"):
            out[name] = {"us": 1e6 * m["loop_s"] / (steps * vehicles), "vehicles": vehicles}
    return out


def fmt(value, digits=0):
    return "n/a" if value is None else "{:,.{}f}".format(value, digits)


def median_run(runs):
    """The run with the median wall time (the lower middle one for an even count)."""
    ordered = sorted(runs, key=lambda r: r["wall_s"])
    return ordered[(len(ordered) - 1) // 2]


def main():
    parser = argparse.ArgumentParser()
    parser.add_argument("--work", required=True)
    parser.add_argument("--repeats", type=int, required=True)
    parser.add_argument("--duration", type=float, required=True)
    parser.add_argument("--seed", required=True)
    parser.add_argument("--load-before", required=True)
    parser.add_argument("--load-after", required=True)
    parser.add_argument("--python", required=True)
    parser.add_argument("--cases", nargs="+", required=True)
    parser.add_argument("--main-flow", type=float, default=0.2, help="main-road veh/s")
    parser.add_argument("--json", default="", help="also write the medians to this file")
    args = parser.parse_args()

    missing = []
    cases = {}
    for name in args.cases:
        runs = []
        for r in range(1, args.repeats + 1):
            run = read_run(os.path.join(args.work, name, str(r)))
            if run is None:
                missing.append("%s #%d" % (name, r))
            else:
                runs.append(run)
        if runs:
            cases[name] = runs

    steps = round(args.duration / 0.1)
    plain = statistics.median(r["wall_s"] for r in cases["plain"]) if "plain" in cases else None
    plain_loop = (statistics.median(r["loop_s"] for r in cases["plain"])
                  if "plain" in cases and all("loop_s" in r for r in cases["plain"]) else None)
    print("Bronx River Parkway scenario, main road at %g veh/s, %g s simulated (%d steps of "
          "0.1 s), seed %s, policy fixed (mu = 0.5), no trajectories unless said; %d runs per "
          "case, interleaved; load average (1, 5, 15 min) %s before and %s after, on %d cores."
          % (args.main_flow, args.duration, steps, args.seed, args.repeats, args.load_before,
             args.load_after, os.cpu_count()))
    print("Python client run by %s." % args.python)
    print()
    print("| run | wall s, median (all runs) | x plain sumo | loop s, steps/s, x plain | "
          "peak RSS MiB: "
          "client / sumo | simulation us/step | commands us/step | planning us/step | "
          "outputs us/step | rest of controller us/step | start-up + shut-down s |")
    print("| --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- |")
    medians = {}
    rss = {}
    for name in args.cases:
        if name not in cases:
            print("| %s | failed | | | | | | | | | |" % LABELS[name])
            continue
        runs = cases[name]
        wall = statistics.median(r["wall_s"] for r in runs)
        medians[name] = wall
        m = median_run(runs)
        all_walls = ", ".join(fmt(r["wall_s"], 2) for r in runs)
        ratio = fmt(wall / plain, 2) if plain else "n/a"
        sim = cmd = plan = out = rest = None
        if "metrics" in m:
            x = m["metrics"]
            sim, cmd = x["simulation_us_per_step"], x["command_us_per_step"]
            plan, out = x["planning_us_per_step"], x["output_us_per_step"]
            rest = x["controller_us_per_step"] - cmd - plan - out
        elif "client" in m:
            x = m["client"]
            sim, cmd = x["simulation_us_per_step"], x["command_us_per_step"]
            rest = x["controller_us_per_step"] - cmd
        loop_s = m.get("loop_s")
        overhead = None if loop_s is None else m["wall_s"] - loop_s
        if loop_s is None:
            loop = "n/a"
        else:
            loop = "%s, %s, %s" % (fmt(loop_s, 2), fmt(steps / loop_s) if loop_s > 0 else "n/a",
                                   fmt(loop_s / plain_loop, 1) if plain_loop else "n/a")
        if "sumo_rss_kib" in m:
            sumo_mib = m["sumo_rss_kib"] / 1024.0
            if "client" in m:
                client_mib = fmt(m["client"]["client_peak_rss_mib"], 0)
            elif m["max_rss_kib"] > m["sumo_rss_kib"]:
                client_mib = fmt(m["max_rss_kib"] / 1024.0, 0)
            else:
                client_mib = "<= " + fmt(sumo_mib, 0)
            memory = "%s / %s" % (client_mib, fmt(sumo_mib, 0))
            rss[name] = m["max_rss_kib"] / 1024.0
        else:
            rss[name] = m["max_rss_kib"] / 1024.0
            memory = "%s (one process)" % fmt(rss[name], 0)
        print("| %s | %s (%s) | %s | %s | %s | %s | %s | %s | %s | %s | %s |" % (
            LABELS[name], fmt(wall, 2), all_walls, ratio, loop, memory,
            fmt(sim), fmt(cmd), "-" if plan is None else fmt(plan), "-" if out is None else
            fmt(out), fmt(rest), fmt(overhead, 2)))
    print()
    for name in args.cases:
        if name not in cases:
            continue
        m = median_run(cases[name])
        if "client" in m:
            c = m["client"]
            print("- %s: %.1f vehicles per step, %.1f commands per step (counted)." % (
                LABELS[name], c["mean_vehicles_per_step"], c["commands"] / c["steps"]))
        elif "metrics" in m:
            x = m["metrics"]
            print("- %s: %.1f vehicles per step (from the summary's vehicles), %d merges, "
                  "%d collisions, %d teleports." % (
                      LABELS[name], m["vehicle_steps"] / x["steps"], x["merges"],
                      x["collisions"], x["teleports"]))
    print()
    per_vehicle = vehicle_step_costs(cases, steps)
    if per_vehicle:
        print("Loop time per vehicle-step (us; plain sumo's vehicles are the libsumo daemon's, "
              "the same route file and seed):")
        for name in args.cases:
            if name in per_vehicle:
                print("- %s: %.2f us (%.1f vehicles per step)" % (
                    LABELS[name], per_vehicle[name]["us"], per_vehicle[name]["vehicles"]))
        print()
    if args.json:
        with open(args.json, "w") as f:
            json.dump({"main_flow_vps": args.main_flow, "duration_s": args.duration,
                       "cases": {name: {"wall_s": medians[name],
                                        "loop_s": median_run(cases[name]).get("loop_s"),
                                        **({"us_per_vehicle_step": per_vehicle[name]["us"],
                                            "vehicles_per_step": per_vehicle[name]["vehicles"]}
                                           if name in per_vehicle else {})}
                                 for name in medians}}, f, indent=1)
    print("Aims:")

    def aim(text, ratio, limit, larger, unit="x"):
        if ratio is None:
            print("- %s: n/a (no figure: a run failed, or too short to resolve)." % text)
            return
        met = ratio >= limit if larger else ratio < limit
        print("- %s: %.2f%s, %s." % (text, ratio, unit, "met" if met else "NOT met"))

    def loop_median(name):
        loops = [x["loop_s"] for x in cases.get(name, []) if "loop_s" in x]
        return statistics.median(loops) if loops else None

    def quotient(a, b):
        return a / b if a is not None and b else None

    aim("daemon on libsumo within 1.25x of plain sumo (wall time, end to end)",
        quotient(medians.get("libsumo"), plain), 1.25, False)
    aim("the same, loop only (the daemon's loop time against sumo's own Duration)",
        quotient(loop_median("libsumo"), plain_loop), 1.25, False)
    for traci, py in (("libtraci", "python"), ("libtraci_pinned", "python_pinned")):
        aim("%s at least 2x faster than %s (wall time, end to end)" % (LABELS[traci], LABELS[py]),
            quotient(medians.get(py), medians.get(traci)), 2.0, True)
        aim("the same, loop only", quotient(loop_median(py), loop_median(traci)), 2.0, True)
    if "traci_batched" in cases:
        aim("%s at least 4x faster than %s (wall time, end to end)"
            % (LABELS["traci_batched"], LABELS["python"]),
            quotient(medians.get("python"), medians.get("traci_batched")), 4.0, True)
        aim("%s within 2x of %s (wall time, end to end)"
            % (LABELS["traci_batched"], LABELS["libsumo"]),
            quotient(medians.get("traci_batched"), medians.get("libsumo")), 2.0, False)
    aim("%s no slower than %s (wall time, end to end)"
        % (LABELS["libsumo_trajectories"], LABELS["plain_fcd"]),
        quotient(medians.get("libsumo_trajectories"), medians.get("plain_fcd")), 1.0, False)
    aim("peak RSS under 150 MiB on libsumo", rss.get("libsumo"), 150.0, False, " MiB")
    if missing:
        print("\nFailed or incomplete runs (no figures): " + ", ".join(missing))
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main())
