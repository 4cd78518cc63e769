#!/usr/bin/env python3
"""A Python TraCI client doing the daemon's I/O, for the cost-of-control benchmark.

It launches a headless `sumo` on a .sumocfg with the options the daemon passes
(daemon/sumo/src/options.cpp, SumoArguments), and every step does what the daemon's libtraci
backend and control loop send and read:

  - one simulation subscription (time, departed, arrived, teleport start/end, colliding,
    minimum expected vehicles), answered inside the step command;
  - each departed vehicle subscribed once to road id, lane position, speed, acceleration,
    length and route id, and all of them read every step;
  - speed mode 32 once per vehicle, then setSpeed(v + a dt) for every vehicle every step.

The acceleration is the cruise controller for a lone vehicle (docs/model.md, reading of the seed, item 2, with no
neighbour within lambda): a = -(mu + g(0)) (v - v*), g(0) = v_max f(0) / (v* (v_max - v*)),
f(0) = eps / 2. The point is equal I/O, not identical control: ramp vehicles get the same law.

Prints wall time and steps per second; --json FILE also writes the figures as JSON.
Uses Debian's sumo-tools (the traci package under $SUMO_HOME/tools, default /usr/share/sumo).
"""
import argparse
import json
import os
import resource
import socket
import subprocess
import sys
import tempfile
import time

SUMO_HOME = os.environ.setdefault("SUMO_HOME", "/usr/share/sumo")
sys.path.insert(0, os.path.join(SUMO_HOME, "tools"))
import traci  # noqa: E402  (after the path set-up above)
import traci.constants as tc  # noqa: E402

# Seed Section 4: v* = 30 m/s, v_max = 35 m/s, eps = 0.2; mu = 0.5.
DESIRED_SPEED_MPS = 30.0
MAX_SPEED_MPS = 35.0
SMOOTHING_MPS2 = 0.2
SPEED_MODE_ALL_CHECKS_OFF = 32

SIMULATION_VARIABLES = [
    tc.VAR_TIME, tc.VAR_DEPARTED_VEHICLES_IDS, tc.VAR_ARRIVED_VEHICLES_IDS,
    tc.VAR_TELEPORT_STARTING_VEHICLES_IDS, tc.VAR_TELEPORT_ENDING_VEHICLES_IDS,
    tc.VAR_COLLIDING_VEHICLES_IDS, tc.VAR_MIN_EXPECTED_VEHICLES,
]
VEHICLE_VARIABLES = [
    tc.VAR_ROAD_ID, tc.VAR_LANEPOSITION, tc.VAR_SPEED, tc.VAR_ACCELERATION, tc.VAR_LENGTH,
    tc.VAR_ROUTE_ID,
]


def sumo_arguments(args, port):
    """The daemon's SumoArguments() for a libtraci launch with default LaunchOptions."""
    return [
        args.sumo_binary, "-c", args.sumocfg,
        "--step-length", repr(args.step_length), "--seed", str(args.seed),
        "--step-method.ballistic", "true", "--collision.mingap-factor", "0",
        "--collision.action", "warn", "--time-to-teleport", "300", "--no-step-log", "true",
        "--remote-port", str(port), "--num-clients", "1",
    ]


def free_port():
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def port_is_listening(port):
    """As the daemon does: a probe connection would be taken by sumo as its client."""
    for table in ("/proc/net/tcp", "/proc/net/tcp6"):
        try:
            with open(table) as f:
                next(f)
                for line in f:
                    fields = line.split()
                    if int(fields[1].rsplit(":", 1)[1], 16) == port and fields[3] == "0A":
                        return True
        except OSError:
            continue
    return False


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--sumocfg", required=True)
    parser.add_argument("--duration", type=float, default=600.0, help="simulated seconds")
    parser.add_argument("--seed", type=int, default=42)
    parser.add_argument("--step-length", type=float, default=0.1)
    parser.add_argument("--mu", type=float, default=0.5)
    parser.add_argument("--sumo-binary", default="sumo")
    parser.add_argument("--sumo-output", default="", help="file for sumo's stdout and stderr")
    parser.add_argument("--json", default="", help="also write the figures to this file")
    args = parser.parse_args()
    if not (args.duration > 0.0 and args.step_length > 0.0 and args.mu > 0.0):
        parser.error("duration, step-length and mu must be > 0")

    eps = SMOOTHING_MPS2
    g0 = MAX_SPEED_MPS * (eps / 2.0) / (DESIRED_SPEED_MPS * (MAX_SPEED_MPS - DESIRED_SPEED_MPS))
    gain = args.mu + g0  # 1/s
    dt = args.step_length
    steps = int(round(args.duration / dt))

    start = time.perf_counter()
    port = free_port()
    # Like the daemon: sumo's output goes to a file (a temporary one unless named), whose last
    # lines explain a failed launch.
    log_path = args.sumo_output
    if not log_path:
        fd, log_path = tempfile.mkstemp(prefix="traci-client-sumo-")
        os.close(fd)
    with open(log_path, "w") as output:
        sumo = subprocess.Popen(sumo_arguments(args, port), stdout=output,
                                stderr=subprocess.STDOUT)
    deadline = time.monotonic() + 30.0
    while not port_is_listening(port):
        if sumo.poll() is not None or time.monotonic() > deadline:
            sumo.kill()
            sumo.wait()
            with open(log_path) as log:
                tail = " | ".join(line.strip() for line in log.readlines()[-3:])
            sys.stderr.write("traci_client: sumo did not listen on port %d (exit %s): %s\n"
                             % (port, sumo.returncode, tail))
            return 1
        time.sleep(0.005)
    traci.init(port, numRetries=0, proc=sumo)
    traci.simulation.subscribe(SIMULATION_VARIABLES)
    startup_s = time.perf_counter() - start

    speed_mode_sent = set()
    simulation_s = 0.0
    command_s = 0.0
    vehicle_steps = 0
    commands = 0
    vanished_commands = 0
    collisions = 0
    loop_start = time.perf_counter()
    for _ in range(steps):
        t0 = time.perf_counter()
        traci.simulationStep()
        sim = traci.simulation.getSubscriptionResults()
        arrived = set(sim[tc.VAR_ARRIVED_VEHICLES_IDS])
        for vid in sim[tc.VAR_DEPARTED_VEHICLES_IDS]:
            if vid in arrived:
                continue
            try:
                traci.vehicle.subscribe(vid, VEHICLE_VARIABLES)
            except traci.TraCIException:
                continue
        vehicles = traci.vehicle.getAllSubscriptionResults()
        collisions += len(sim[tc.VAR_COLLIDING_VEHICLES_IDS])
        t1 = time.perf_counter()
        simulation_s += t1 - t0
        for vid, state in vehicles.items():
            if not state or not state[tc.VAR_ROAD_ID]:
                continue  # Teleporting: the daemon does not command it either.
            v = state[tc.VAR_SPEED]
            a = -gain * (min(v, MAX_SPEED_MPS) - DESIRED_SPEED_MPS)
            speed = min(max(v + a * dt, 0.0), MAX_SPEED_MPS)
            vehicle_steps += 1
            c0 = time.perf_counter()
            try:
                if vid not in speed_mode_sent:
                    traci.vehicle.setSpeedMode(vid, SPEED_MODE_ALL_CHECKS_OFF)
                    speed_mode_sent.add(vid)
                    commands += 1
                traci.vehicle.setSpeed(vid, speed)
                commands += 1
            except traci.TraCIException:
                vanished_commands += 1
            command_s += time.perf_counter() - c0
        for vid in arrived:
            speed_mode_sent.discard(vid)
    loop_s = time.perf_counter() - loop_start
    traci.close()
    sumo.wait(timeout=30)
    if not args.sumo_output:
        os.remove(log_path)
    wall_s = time.perf_counter() - start

    figures = {
        "client": "python-traci",
        "sumo_exit_code": sumo.returncode,
        "steps": steps,
        "vehicle_steps": vehicle_steps,
        "mean_vehicles_per_step": vehicle_steps / steps,
        "commands": commands,
        "vanished_commands": vanished_commands,
        "collision_reports": collisions,
        "wall_s": wall_s,
        "startup_s": startup_s,
        "loop_wall_s": loop_s,
        "steps_per_second": steps / loop_s,
        "simulation_us_per_step": 1e6 * simulation_s / steps,
        "command_us_per_step": 1e6 * command_s / steps,
        "controller_us_per_step": 1e6 * (loop_s - simulation_s) / steps,
        "client_peak_rss_mib": resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0,
    }
    if args.json:
        with open(args.json, "w") as f:
            json.dump(figures, f, indent=1)
            f.write("\n")
    print("traci_client: %d steps (%.1f vehicles/step) in %.2f s wall (loop %.2f s): "
          "%.0f steps/s" % (steps, figures["mean_vehicles_per_step"], wall_s, loop_s,
                            figures["steps_per_second"]))
    return 0 if sumo.returncode == 0 else 1


if __name__ == "__main__":
    sys.exit(main())
