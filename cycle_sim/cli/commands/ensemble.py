"""cycle-sim ensemble: N runs from perturbed straight running in one compiled call."""
import argparse
import json
import sys

EXAMPLES = """examples:
  cycle-sim ensemble --machine sl2001 --speed 13 --count 1000 --duration 5 --perturb roll=0.01 --json -o ens
  cycle-sim ensemble --machine sl2001 --speed 40 --count 200 --perturb steer_rate=0.5 --vary Cp_str=4:9 --seed 1

Every run starts from the straight-running state at --speed (as cycle-sim
simulate) plus normal draws: --perturb STATE=SD (any state name, SD its
standard deviation; repeatable).  --vary PARAM=LO:HI draws a machine
parameter per run from --levels equally spaced values in [LO, HI] (the
parameter is compiled into the kernel: one kernel and trim per value drawn,
a compile each the first time).  A run fails when it blows up (non-finite,
singular) or passes |roll| > --roll-limit or |steer| > --steer-limit.
-o OUT writes OUT/summary.json, OUT/runs.csv (one row per run: draws and
results) and OUT/ensemble.png (envelopes and distributions)."""


def register(sub):
    p = sub.add_parser("ensemble", help="many runs with perturbed initial states / parameter draws, batched in C",
                       epilog=EXAMPLES, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--machine", required=True, metavar="NAME", help="machine name or path to a machine YAML file")
    p.add_argument("--speed", type=float, required=True, metavar="V", help="forward speed (m/s)")
    p.add_argument("--count", type=int, default=100, metavar="N", help="number of runs (default 100)")
    p.add_argument("--duration", type=float, default=5.0, metavar="T", help="simulated time per run (s, default 5)")
    p.add_argument("--step", type=float, default=1e-3, metavar="DT", help="RK4 step (s, default 0.001)")
    p.add_argument("--sample", type=float, default=0.005, metavar="DT",
                   help="recording period of roll/steer and their rates (s, default 0.005)")
    p.add_argument("--perturb", action="append", default=[], metavar="STATE=SD",
                   help="normal perturbation of an initial state (repeatable)")
    p.add_argument("--vary", action="append", default=[], metavar="PARAM=LO:HI",
                   help="machine parameter drawn per run (repeatable)")
    p.add_argument("--levels", type=int, default=5, metavar="K", help="values per --vary range (default 5)")
    p.add_argument("--seed", type=int, default=None, metavar="S", help="seed of the numpy Generator")
    p.add_argument("--roll-limit", type=float, default=1.0, metavar="RAD", help="|roll| that ends a run (default 1)")
    p.add_argument("--steer-limit", type=float, default=1.0, metavar="RAD", help="|steer| that ends a run (default 1)")
    p.add_argument("--threads", type=int, default=1, metavar="K", help="runs stepped in K threads (default 1)")
    p.add_argument("--road", metavar="KEY=VALUE,...",
                   help="a road under the wheels along the straight path (the keys of a scenario's road block, e.g. "
                        "type=iso8608,iso_class=C): an ISO 8608 road gets a seed per run, drawn from --seed")
    p.add_argument("--numpy", action="store_true", help="the numpy reference path instead of the compiled one")
    p.add_argument("-o", "--out", metavar="DIR", help="write summary.json, runs.csv and ensemble.png into DIR")
    p.add_argument("--json", action="store_true", help="print the summary as one JSON object")
    p.set_defaults(func=run)


def run(args):
    from cycle_sim.errors import ConfigError
    from cycle_sim.run.ensemble import parse_perturb, parse_vary, run_ensemble, write_outputs

    perturb = dict(parse_perturb(t) for t in args.perturb)
    vary = {}
    for t in args.vary:
        name, lo, hi = parse_vary(t)
        vary[name] = (lo, hi)
    if args.count <= 0:
        raise ConfigError(f"--count {args.count}: expected a positive number of runs")
    road = None
    if args.road:
        from cycle_sim.run.inputs import parse_road
        road = parse_road(args.road)
    for opt, v in (("--roll-limit", args.roll_limit), ("--steer-limit", args.steer_limit)):
        if not v > 0:
            raise ConfigError(f"{opt} {v}: expected a positive angle in rad")
    res = run_ensemble(args.machine, args.speed, args.count, args.duration, step=args.step, perturb=perturb,
                       vary=vary, levels=args.levels, seed=args.seed, sample=args.sample,
                       limits={"roll": args.roll_limit, "steer": args.steer_limit},
                       fast=False if args.numpy else None, threads=args.threads, road=road)
    s = res.summary
    if args.out:
        write_outputs(res, args.out)
        s["out"] = str(args.out)
    if args.json:
        json.dump(s, sys.stdout, indent=1)
        sys.stdout.write("\n")
        return 0
    pr, ps = s["peak_roll_rad"], s["peak_steer_rad"]
    print(f"{s['machine']} at {s['speed_m_s']:g} m/s: {s['count']} runs x {s['duration_s']:g} s, {s['steps']} RK4 steps "
          f"in {s['wall_seconds']:.2f} s ({s['steps_per_second']:.0f} steps/s, {s['path']} path, {s['groups']} kernel(s))")
    if pr.get("n"):
        print(f"peak |roll| median {pr['p50']:.4g} rad (5-95 %: {pr['p05']:.4g} .. {pr['p95']:.4g}), "
              f"peak |steer| median {ps['p50']:.4g} rad (5-95 %: {ps['p05']:.4g} .. {ps['p95']:.4g})")
    pp = s.get("peak_pitch_rate_rad_s")
    if pp and pp.get("n"):
        print(f"road {s['road']['type']}: peak |pitch rate| median {pp['p50']:.4g} rad/s "
              f"(5-95 %: {pp['p05']:.4g} .. {pp['p95']:.4g})")
    for k, v in s.items():
        if k.startswith("decay_") and v.get("n"):
            print(f"{k[6:-4]} decay rate median {v['p50']:.3g} 1/s (5-95 %: {v['p05']:.3g} .. {v['p95']:.3g})")
    f = s["failures"]
    print(f"failures: {f['count']} (singular {f['singular']}, non-finite {f['non_finite']}, limit {f['limit']})")
    if args.out:
        print(f"wrote {args.out}/summary.json, runs.csv, ensemble.png")
    return 0
