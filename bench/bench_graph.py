"""Benchmark: simulated seconds per wall second of the whole ROS 2 graph.

The graph (dynamics, controller, road, recorder) runs a lockstep SL2001
straight-running scenario with a sine road at a 1 kHz exchange (dt = 1 ms,
one RK4 step per exchange; /cycle/odom and /cycle/joint_states at 100 Hz, and
also at every exchange): in one process (one EventsExecutor) and with one
process per node.  Baseline in the same run: the same loop without ROS
(cycle_sim.run.offline.run_offline): the compiled whole-run loop
(``stretches=True``: controllers, road and RK4 in C), and beside it the
Python per-exchange reference loop (the same classes and conversions as the
nodes) and the compiled RK4 kernel alone (the whole run in one call, inputs
held), interleaved in one process, best and median of --offline-repeat.  Also
printed: the 100 Hz exchange of the shipped scenarios (dt 2 ms x 5), and
both on the numpy right-hand side (the reference path, ``fast: false``).

    python bench/bench_graph.py [--duration 1.0] [--repeat 1] [--json]

Each measurement runs in a fresh interpreter (best of --repeat).

The rate counts only the exchanges (from t = 0 to the end), not the start-up
(imports, trim, discovery), which is printed separately.
"""
from __future__ import annotations

import argparse
import json
import os
import sys
import tempfile
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))
os.environ.setdefault("ROS_AUTOMATIC_DISCOVERY_RANGE", "LOCALHOST")
os.environ.setdefault("RMW_IMPLEMENTATION", "rmw_fastrtps_cpp")

from cycle_sim.nodes.launcher import run_scenario  # noqa: E402
from cycle_sim.run.offline import run_offline  # noqa: E402
from cycle_sim.run.scenario import scenario_from_dict  # noqa: E402


def scenario(duration: float, dt: float, exchange: float, fast: bool = True, odometry: float = 0.01):
    return scenario_from_dict({"fast": fast, "odometry_period_s": odometry,
        "name": "bench_graph", "machine": "sl2001", "initial": {"speed": 13.0, "kind": "straight"},
        "duration": duration, "dt": dt, "exchange_period": exchange, "lockstep_timeout_s": 20.0,
        "controller": {"speed": {}, "lean": {"roll_ref": 0.0}},
        "road": {"type": "sine", "amplitude": 0.002, "wavelength": 2.6},
    })


# (label, dt, exchange period, odometry period): /cycle/odom + /cycle/joint_states
# at the default 100 Hz, and at every exchange (two more messages per exchange)
CASES = (("1 kHz exchange (dt 1 ms)", 0.001, 0.001, 0.01),
         ("1 kHz, odom every exchange", 0.001, 0.001, 0.0),
         ("100 Hz exchange (dt 2 ms x 5)", 0.002, 0.01, 0.01))
HOWS = ("no ROS (baseline)", "one process", "one process per node")
# beside the baseline (the compiled loop), in the same process, interleaved
OFFLINE = (("no ROS (baseline)", "compiled loop"), ("no ROS, Python per exchange", "python"),
           ("no ROS, Python stretches", "stretches"), ("kernel alone (RK4, inputs held)", "kernel"))


def offline_rows(sc, duration: float, rhs: str, repeat: int) -> list:
    """The no-ROS variants interleaved (one call of each per round): rows with best and median."""
    import statistics

    from cycle_sim.run.run import Run

    def compiled():
        res = run_offline(sc, stretches=True, compiled=True)
        if res["loop"] != "compiled":
            raise SystemExit(f"the compiled loop did not run ({res['loop']})")
        return res["wall_seconds"]

    def python():
        return run_offline(sc)["wall_seconds"]

    def stretches():                             # the controllers in Python between compiled RK4 stretches
        return run_offline(sc, stretches=True, compiled=False)["wall_seconds"]

    run = Run.from_scenario(sc)

    def kernel():
        t0 = time.perf_counter()
        _, status, _ = run.kernel.rk4(0.0, run.sim.x0, run.sim.dt, run.sim.inputs0,
                                      run.n_exchanges * run.sim.substeps)
        wall = time.perf_counter() - t0
        assert status == 0
        return wall

    variants = [compiled, python, stretches, kernel] if run.kernel is not None else [python]
    if run.kernel is not None:
        compiled()                               # the loop part built or loaded before timing
    walls = {f.__name__: [] for f in variants}
    for _ in range(max(1, repeat)):
        for f in variants:
            walls[f.__name__].append(f())
    rows = []
    for how, name in OFFLINE:
        key = {"compiled loop": "compiled"}.get(name, name)
        if key not in walls:
            continue
        rates = [duration / w for w in walls[key]]
        rows.append({"how": how, "rhs": rhs, "sim_per_wall": max(rates), "median": statistics.median(rates),
                     "startup_s": None, "runs": len(rates)})
    if run.kernel is None:                       # numpy: the reference loop is the baseline
        rows[0]["how"] = HOWS[0]
    return rows


def measure(case: int, how: int, duration: float, fast: bool, repeat: int = 7):
    """One measurement (run in a fresh interpreter by main, so that cases do not share threads)."""
    label, dt, exchange, odometry = CASES[case]
    sc = scenario(duration, dt, exchange, fast, odometry)
    rhs = "compiled" if fast else "numpy"
    if how == 0:
        return [dict(r, case=label) for r in offline_rows(sc, duration, rhs, repeat)]
    with tempfile.TemporaryDirectory() as tmp:
        t0 = time.monotonic()
        s = run_scenario(sc, str(Path(tmp) / "bag"), processes=(how == 2))
        total = time.monotonic() - t0
    dyn = s["dynamics"]
    if s["exit_code"] != 0:
        raise SystemExit(f"{label}, {HOWS[how]}: run failed: {dyn.get('failure')}")
    lost = sum((c["published"] or 0) - (c["recorded"] or 0) for c in s["topics"].values())
    return {"case": label, "rhs": dyn.get("rhs", rhs), "how": HOWS[how], "sim_per_wall": dyn["sim_per_wall"],
            "startup_s": total - dyn["wall_seconds"], "exchanges_per_s": dyn["exchanges"] / dyn["wall_seconds"],
            "messages": (s.get("recorder") or {}).get("total"), "lost": lost}


def main(argv=None) -> int:
    import subprocess

    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--duration", type=float, default=1.0, help="simulated seconds per case (default 1)")
    ap.add_argument("--repeat", type=int, default=1, help="best of N runs per case (default 1)")
    ap.add_argument("--json", action="store_true")
    ap.add_argument("--numpy-duration", type=float, default=0.3,
                    help="simulated seconds of the numpy (reference) cases (default 0.3)")
    ap.add_argument("--offline-repeat", type=int, default=7,
                    help="interleaved rounds of the no-ROS variants, in one process (default 7)")
    ap.add_argument("--one", nargs=3, type=int, metavar=("CASE", "HOW", "FAST"), help=argparse.SUPPRESS)
    args = ap.parse_args(argv)
    if args.one:
        print(json.dumps(measure(args.one[0], args.one[1], args.duration, bool(args.one[2]), args.offline_repeat)),
              flush=True)
        return 0
    rows = []
    for case, how, fast in [(c, h, f) for f in (1, 0) for c in range(len(CASES)) for h in range(len(HOWS))]:
        if True:
            best = None
            duration = args.duration if fast else args.numpy_duration
            for _ in range(1 if how == 0 else max(1, args.repeat)):
                out = subprocess.run([sys.executable, __file__, "--one", str(case), str(how), str(fast),
                                      "--duration", str(duration), "--offline-repeat", str(args.offline_repeat)],
                                     capture_output=True, text=True)
                if out.returncode != 0:
                    print(out.stderr[-2000:], file=sys.stderr)
                    return 1
                row = json.loads(out.stdout.strip().splitlines()[-1])
                if how == 0:             # the no-ROS variants: best and median already, interleaved
                    best = row
                elif best is None or row["sim_per_wall"] > best["sim_per_wall"]:
                    best = row
            rows += best if isinstance(best, list) else [best]
    for r in rows:
        base = next(b for b in rows if b["case"] == r["case"] and b["rhs"] == r["rhs"]
                    and b["how"] == HOWS[0])
        r["vs_baseline"] = r["sim_per_wall"] / base["sim_per_wall"]
    if args.json:
        print(json.dumps(rows, indent=1))
        return 0
    print(f"SL2001, lockstep, {args.duration:g} s simulated per case ({args.numpy_duration:g} s on numpy), "
          f"recorder on, {os.cpu_count()} CPUs, load {os.getloadavg()[0]:.1f}")
    print(f"no-ROS rows: {args.offline_repeat} interleaved rounds in one process, best (median); the others "
          f"best of {args.repeat}")
    print(f"{'case':32s} {'rhs':9s} {'how':32s} {'sim s/wall s':>12s} {'(median)':>9s} {'vs no-ROS':>9s} "
          f"{'exch/s':>8s} {'startup s':>9s} {'lost':>5s}")
    for r in rows:
        med = f"({r['median']:.1f})" if r.get("median") is not None else ""
        print(f"{r['case']:32s} {r['rhs']:9s} {r['how']:32s} {r['sim_per_wall']:12.3f} {med:>9s} {r['vs_baseline']:9.2f} "
              f"{r.get('exchanges_per_s', float('nan')):8.0f} "
              f"{(r['startup_s'] if r['startup_s'] is not None else float('nan')):9.2f} "
              f"{r.get('lost', 0):5d}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
