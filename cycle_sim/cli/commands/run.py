"""cycle-sim run: start the whole ROS 2 graph of a scenario and record a bag."""
import argparse
import json
import signal
import threading

from cycle_sim.errors import ConfigError

EXAMPLES = """examples:
  cycle-sim run config/scenarios/straight_13.yaml --bag out/straight_13
  cycle-sim run straight_40 --duration 1 --processes --bag out/s40
  cycle-sim run cornering_13_pitch --mode realtime --no-bag
  cycle-sim run braking_front_90 --json --bag out/brake90
  cycle-sim run cornering_13_pitch --offline --step 0.001 --out run.npz

SCENARIO is a file stem of config/scenarios or a path to a scenario YAML
file (machine, initial condition, controller, road, duration, mode; see
docs/ros_interface.md).  The graph (dynamics, controller, road and recorder
nodes) runs in this process on one executor, or with --processes one
process per node.  lockstep (the default) advances the simulation only when
the controller's command and the road surface for the step have arrived:
the same scenario gives the same bag payloads, byte for byte.  realtime
paces the simulation to the wall clock and holds the latest inputs.
--offline runs the same loop without ROS (no nodes, no bag): the thesis's
speed and lean controllers once per exchange, their commands held over a
compiled RK4 stretch; the arrays equal the lockstep graph's (--out writes
them to .npz).

Exit status: 0 run complete and bag closed; 1 run aborted (a missing or dead
node, a numerical failure: a diagnostic says which, the bag is closed and
readable); 2 bad scenario or option; 130 interrupted (Ctrl-C; bag closed)."""


def register(sub):
    p = sub.add_parser("run", help="run a scenario's ROS 2 graph (dynamics, controller, road, recorder)",
                       epilog=EXAMPLES, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("scenario", metavar="SCENARIO", help="scenario name (config/scenarios) or YAML path")
    p.add_argument("--bag", metavar="DIR", help="bag directory to record (default: NAME_<date-time>)")
    p.add_argument("--no-bag", action="store_true", help="run without a recorder")
    p.add_argument("--duration", type=float, metavar="T", help="simulated seconds (overrides the scenario)")
    p.add_argument("--mode", choices=("lockstep", "realtime"), help="override the scenario's mode")
    p.add_argument("--processes", action="store_true", help="one process per node instead of one executor")
    p.add_argument("--json", action="store_true", help="print one JSON summary object on stdout")
    p.add_argument("--offline", action="store_true", help="without ROS: the controllers between compiled RK4 stretches (no bag)")
    p.add_argument("--step", type=float, metavar="DT", help="with --offline: RK4 step (s; overrides the scenario's dt)")
    p.add_argument("--out", metavar="FILE.npz", help="with --offline: write time, state, outputs, road heights")
    p.set_defaults(func=run)


def _print_summary(summary):
    dyn = summary.get("dynamics") or {}
    rate = dyn.get("sim_per_wall")
    print(f"{summary['scenario']}: {dyn.get('state', '?')} - {dyn.get('sim_seconds', 0):g} s simulated"
          + (f" in {dyn['wall_seconds']:.2f} s wall ({rate:.3f} sim s per wall s)" if rate else "")
          + f", {dyn.get('mode', '?')}, {'one process per node' if summary['processes'] else 'one process'}")
    if dyn.get("failure"):
        print(f"aborted: {dyn['failure']}")
    if summary.get("bag"):
        rec = summary.get("recorder") or {}
        print(f"bag {summary['bag']}: {rec.get('total', 0)} messages")
        width = max((len(t) for t in summary.get("topics", {})), default=10)
        print(f"  {'topic':<{width}}  published  recorded")
        for topic, c in summary.get("topics", {}).items():
            pub = "-" if c["published"] is None else str(c["published"])
            rc = "-" if c["recorded"] is None else str(c["recorded"])
            print(f"  {topic:<{width}}  {pub:>9}  {rc:>8}")


def run_offline(args):
    """--offline: the lockstep loop without ROS, the controllers between compiled stretches."""
    import time

    from cycle_sim.run.offline import run_offline as loop
    from cycle_sim.run.scenario import load_scenario

    for opt in ("bag", "no_bag", "processes", "mode"):
        if getattr(args, opt):
            raise ConfigError(f"--offline runs without ROS: --{opt.replace('_', '-')} does not apply")
    if args.step is not None and not args.step > 0:
        raise ConfigError(f"--step {args.step:g}: expected a positive number of seconds")
    if args.out and not args.out.endswith(".npz"):
        raise ConfigError(f"--out {args.out!r}: expected a file name ending in .npz")
    sc = load_scenario(args.scenario).with_overrides(duration=args.duration)
    if sc.manoeuvre:
        raise ConfigError(f"{args.scenario}: its controller is a rider ({sc.manoeuvre}); offline, a rider runs as "
                          f"cycle-sim manoeuvre NAME --speed V (the same rider between compiled stretches)")
    if args.step is not None:
        sc.dt = args.step
    cpu = time.process_time()        # cpu_seconds: the set-up (trim, kernel) and the loop
    res = loop(sc, stretches=True)
    cpu = time.process_time() - cpu
    sim = float(res["time"][-1])
    wall = res["wall_seconds"]
    summary = {"scenario": sc.name, "machine": sc.machine, "mode": "offline", "sim_seconds": sim,
               "step_s": sc.dt, "exchange_period_s": sc.exchange_period, "exchanges": len(res["time"]),
               "loop_wall_seconds": wall, "realtime_factor": sim / wall if wall > 0 else None,
               "cpu_seconds": cpu, "stopped": res["stopped"], "suspension_events": res["suspension_events"],
               "loop": res.get("loop")}
    names = res["state_names"]
    for nm in ("u_fwd", "roll"):
        if nm in names:
            summary[f"final_{nm}"] = float(res["state"][-1, names.index(nm)])
    if args.out:
        import numpy as np
        np.savez(args.out, time=res["time"], state=res["state"], state_names=np.array(names),
                 outputs=res["outputs"], output_names=np.array(res["output_names"]), road=res["road"])
        summary["out"] = args.out
    if args.json:
        print(json.dumps(summary, default=str))
    else:
        print(f"{sc.name}: offline - {sim:g} s simulated in {wall:.2f} s ({summary['realtime_factor']:.1f} x real time; "
              f"RK4 {sc.dt:g} s, controller every {sc.exchange_period:g} s; {res.get('loop')} loop)")
        for ev in res["suspension_events"]:
            print(f"  {ev}")
        if args.out:
            print(f"  wrote {args.out}")
    return 1 if res["stopped"] else 0


def run(args):
    if args.offline:
        return run_offline(args)
    if args.step is not None or args.out:
        raise ConfigError("--step and --out: only with --offline (the graph takes dt from the scenario)")
    from cycle_sim.nodes.launcher import default_bag_dir, run_scenario
    from cycle_sim.run.scenario import load_scenario

    if args.duration is not None and not args.duration > 0:
        raise ConfigError(f"--duration {args.duration:g}: expected a positive number of seconds")
    if args.bag and args.no_bag:
        raise ConfigError("--bag and --no-bag: choose one")
    sc = load_scenario(args.scenario).with_overrides(duration=args.duration, mode=args.mode)
    bag = None if args.no_bag else (args.bag or default_bag_dir(sc))
    stop = threading.Event()
    # Ctrl-C, kill, a closed terminal: stop the graph in order, close the bag (exit 130)
    previous = {s: signal.signal(s, lambda *_: stop.set()) for s in (signal.SIGINT, signal.SIGTERM, signal.SIGHUP)}

    def started(pids, pgid=None):
        print(json.dumps({"launcher": {"pids": pids, "pgid": pgid}}), flush=True)

    try:
        summary = run_scenario(sc, bag, processes=args.processes, stop=stop,
                               on_started=started if args.processes else None)
    finally:
        for s, handler in previous.items():
            signal.signal(s, handler)
    if args.json:
        print(json.dumps(summary, default=str), flush=True)    # one line (after the launcher's pids line)
    else:
        _print_summary(summary)
    return summary["exit_code"]
