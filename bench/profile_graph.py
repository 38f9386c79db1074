"""Per-exchange budget of the ROS graph in lockstep (bench_graph.py's 1 kHz scenario).

Wraps the nodes' callbacks, rclpy's ``Publisher.publish`` and the bag writer
with exclusive perf_counter timers (a nested timer's time is taken out of its
caller's), runs the graph in one process, and prints microseconds per exchange
per item; what the timers do not cover is the executor, DDS delivery and
rclpy's dispatch.  The timers themselves cost ~0.3 us each (printed).

    python bench/profile_graph.py [--duration 2] [--exchange 0.001] [--dt 0.001] [--offline]

``--offline``: the same for the loop without ROS (run/offline.py), cProfile's top entries.
"""
from __future__ import annotations

import argparse
import os
import sys
import tempfile
import time
from collections import defaultdict
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))
sys.path.insert(0, str(Path(__file__).resolve().parent))
os.environ.setdefault("ROS_AUTOMATIC_DISCOVERY_RANGE", "LOCALHOST")
os.environ.setdefault("RMW_IMPLEMENTATION", "rmw_fastrtps_cpp")

from bench_graph import scenario  # noqa: E402

TOTAL = defaultdict(float)
CALLS = defaultdict(int)
_stack = []
pc = time.perf_counter


def timed(label, fn):
    def wrapper(*a, **k):
        t0 = pc()
        _stack.append(0.0)
        try:
            return fn(*a, **k)
        finally:
            inner = _stack.pop()
            dt = pc() - t0
            TOTAL[label] += dt - inner
            CALLS[label] += 1
            if _stack:
                _stack[-1] += dt
    return wrapper


def patch():
    import rclpy.publisher

    from cycle_sim.bag.writer import BagWriter
    from cycle_sim.nodes import controller, dynamics, recorder, road

    D = dynamics.DynamicsNode
    for name in ("_on_cmd", "_on_road", "_request", "_complete", "_diagnostics", "_publish_odometry"):
        setattr(D, name, timed(f"dynamics.{name}", getattr(D, name)))
    C = controller.ControllerNode
    C._on_state = timed("controller._on_state", C._on_state)
    R = road.RoadNode
    R._on_contacts = timed("road._on_contacts", R._on_contacts)
    mk = recorder.RecorderNode._make_callback

    def make_callback(self, topic):
        return timed("recorder.on_message", mk(self, topic))
    recorder.RecorderNode._make_callback = make_callback
    BagWriter.write = timed("recorder: BagWriter.write", BagWriter.write)
    P = rclpy.publisher.Publisher
    P.publish = timed("rclpy Publisher.publish (DDS write)", P.publish)


def graph(args):
    from cycle_sim.nodes.launcher import run_scenario

    patch()
    sc = scenario(args.duration, args.dt, args.exchange, True, args.odometry)
    with tempfile.TemporaryDirectory() as tmp:
        s = run_scenario(sc, str(Path(tmp) / "bag"), processes=False)
    dyn = s["dynamics"]
    n = dyn["exchanges"]
    wall = dyn["wall_seconds"]
    # timer overhead
    f = timed("overhead", lambda: None)
    t0 = pc()
    for _ in range(10000):
        f()
    over = (pc() - t0) / 10000
    del TOTAL["overhead"], CALLS["overhead"]
    print(f"{n} exchanges, {wall / n * 1e6:.0f} us per exchange ({dyn['sim_per_wall']:.2f} sim s/s with the "
          f"timers; timer cost {over * 1e6:.2f} us per call), recorder {s['recorder']['total']} messages")
    print(f"{'item':42s} {'us/exch':>8s} {'calls/exch':>10s} {'us/call':>8s}")
    covered = 0.0
    for k in sorted(TOTAL, key=TOTAL.get, reverse=True):
        covered += TOTAL[k]
        print(f"{k:42s} {TOTAL[k] / n * 1e6:8.1f} {CALLS[k] / n:10.2f} {TOTAL[k] / max(1, CALLS[k]) * 1e6:8.1f}")
    calls = sum(CALLS.values())
    print(f"{'not in a timer (executor, DDS, dispatch)':42s} {(wall - covered) / n * 1e6:8.1f}   "
          f"(timers: {calls / n:.1f} calls/exch, ~{calls / n * over * 1e6:.0f} us of it)")


def offline(args):
    import cProfile
    import pstats

    from cycle_sim.run.offline import run_offline

    sc = scenario(args.duration, args.dt, args.exchange, True, args.odometry)
    run_offline(sc, 0.05)
    r = run_offline(sc)
    n = len(r["time"])
    print(f"offline: {r['wall_seconds'] / n * 1e6:.1f} us per exchange ({args.duration / r['wall_seconds']:.2f} "
          "sim s/s)")
    pr = cProfile.Profile()
    pr.enable()
    run_offline(sc)
    pr.disable()
    pstats.Stats(pr).sort_stats("tottime").print_stats(18)


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--duration", type=float, default=2.0)
    ap.add_argument("--dt", type=float, default=0.001)
    ap.add_argument("--exchange", type=float, default=0.001)
    ap.add_argument("--odometry", type=float, default=0.01)
    ap.add_argument("--offline", action="store_true")
    args = ap.parse_args()
    (offline if args.offline else graph)(args)


if __name__ == "__main__":
    main()
