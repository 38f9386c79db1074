"""Riders and the thesis controllers in the loop, measured through the commands
users run, each in a fresh process (issue 19 item 2: >= 50x real time at a 1 ms
RK4 step).  Prints figures, asserts nothing.

Commands, interleaved round by round (the machine is shared: best and median):
  cycle-sim manoeuvre double_lane_change --speed 15   (preview rider, 100 Hz)
  cycle-sim manoeuvre slalom                          (preview rider)
  cycle-sim manoeuvre steady_circle                   (preview rider, speed steps)
  cycle-sim run cornering_13_pitch --offline --step 0.001   (thesis speed PI + lean PID, sine road)
  cycle-sim run straight_13 --offline --step 0.001 --duration 20   (thesis PI/PID, flat road)

Per command: the loop's own factor (simulated / wall seconds of the run, the
rider's gain points read from the disk cache included: what the command
prints), and the whole process (start-up, imports, set-up): wall and CPU.
``--baseline DIR`` runs the manoeuvre commands of another checkout (e.g.
/work/main) in the same rounds, as the before figures.

    python bench/bench_riders.py [--rounds N] [--baseline DIR]
"""
import argparse
import json
import os
import resource
import statistics
import subprocess
import sys
import time

HERE = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
COMMANDS = [
    ("manoeuvre double_lane_change 15 m/s", ["manoeuvre", "double_lane_change", "--speed", "15", "--json"]),
    ("manoeuvre slalom", ["manoeuvre", "slalom", "--json"]),
    ("manoeuvre steady_circle", ["manoeuvre", "steady_circle", "--json"]),
    ("run cornering_13_pitch --offline 1 ms", ["run", "cornering_13_pitch", "--offline", "--step", "0.001", "--json"]),
    ("run straight_13 --offline 1 ms 20 s", ["run", "straight_13", "--offline", "--step", "0.001", "--duration", "20",
                                           "--json"]),
]
TARGET = 50.0


def once(root, argv):
    env = dict(os.environ, PYTHONPATH=root)
    r0 = resource.getrusage(resource.RUSAGE_CHILDREN)
    t0 = time.perf_counter()
    p = subprocess.run([sys.executable, "-m", "cycle_sim.cli.main"] + argv, cwd=root, env=env,
                       capture_output=True, text=True)
    wall = time.perf_counter() - t0
    r1 = resource.getrusage(resource.RUSAGE_CHILDREN)
    cpu = (r1.ru_utime - r0.ru_utime) + (r1.ru_stime - r0.ru_stime)
    if p.returncode not in (0, 1):
        return None
    s = json.loads(p.stdout)
    sim = s.get("duration_s", s.get("sim_seconds"))
    return {"sim": sim, "wall": wall, "cpu": cpu, "loop": s.get("realtime_factor"),
            "loop_cpu": s.get("realtime_factor_cpu")}


def main(argv):
    ap = argparse.ArgumentParser()
    ap.add_argument("--rounds", type=int, default=5)
    ap.add_argument("--baseline", metavar="DIR", help="another checkout: its manoeuvre commands as the before figures")
    a = ap.parse_args(argv)
    runs = [(name, HERE, cmd) for name, cmd in COMMANDS]
    if a.baseline:
        runs += [(name + " [baseline]", a.baseline, cmd) for name, cmd in COMMANDS if cmd[0] == "manoeuvre"]
    for _, root, cmd in runs:          # warm: kernels built, gain points on disk
        once(root, cmd)
    res = {name: [] for name, _, _ in runs}
    for _ in range(a.rounds):
        for name, root, cmd in runs:
            r = once(root, cmd)
            if r is not None:
                res[name].append(r)
    print(f"fresh processes, {a.rounds} rounds interleaved (load average {os.getloadavg()[0]:.1f} on {os.cpu_count()} "
          f"cores); x = simulated / seconds; target {TARGET:g} x at a 1 ms step")
    print(f"  {'command':44s} {'sim s':>6s} {'loop x best/med':>16s} {'margin':>7s} {'process wall s':>15s} "
          f"{'process x':>10s} {'process cpu s':>14s}")
    for name, _, _ in runs:
        rs = res[name]
        if not rs:
            print(f"  {name:44s} failed")
            continue
        sim = rs[0]["sim"]
        loops = sorted((r["loop"] for r in rs if r["loop"]), reverse=True)
        walls = sorted(r["wall"] for r in rs)
        cpus = sorted(r["cpu"] for r in rs)
        print(f"  {name:44s} {sim:6.2f} {loops[0]:7.1f}/{statistics.median(loops):<7.1f} {statistics.median(loops) / TARGET:7.2f} "
              f"{walls[0]:6.2f}/{statistics.median(walls):<6.2f}  {sim / walls[0]:5.1f}/{sim / statistics.median(walls):<5.1f}"
              f" {cpus[0]:6.2f}/{statistics.median(cpus):<6.2f}")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
