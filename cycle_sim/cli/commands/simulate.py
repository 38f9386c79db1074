"""cycle-sim simulate: a nonlinear run from straight running at a speed."""
import argparse
import json
import sys
import time
from pathlib import Path

from cycle_sim.errors import ConfigError, ModelError

EXAMPLES = """examples:
  cycle-sim simulate --machine sl2001 --speed 13 --duration 2 --steer-pulse 10:0.1:0.02
  cycle-sim simulate --machine sl2001 --speed 40 --step 0.002 --json --out run.npz
  cycle-sim simulate --machine sharp1971 --speed 6.1538 --steer-pulse 1:0:0.1 --out run.csv

The run starts in straight running at --speed: for free machines (SL2001)
the Newton steady state (suspension sag, wheel spins at the tyres' steady
slip, the rear drive torque that holds the speed, held through the run);
for machines with a prescribed speed / rolling constraints (Sharp models,
benchmark) the exact kinematic state.  Integrator: fixed-step RK4.
--steer-pulse NM:START:LENGTH adds NM newton-metres of steer torque over
the steps round(START/dt) <= k < round((START+LENGTH)/dt) (repeatable);
--sine, --step-input and --input-table add schedules to any input.  The
inputs are data: sampled once per RK4 step and held over it, the whole run
integrated in C (outputs in bulk, travel limits on arrays).  --out writes t, states, inputs and
outputs to .npz (arrays) or .csv (one column each)."""


def _pulse(text):
    import numpy as np
    parts = text.split(":")
    try:
        if len(parts) != 3:
            raise ValueError
        nm, start, length = (float(p) for p in parts)
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r}: expected NM:START:LENGTH, e.g. 10:0.1:0.02") from None
    if not (np.isfinite(nm) and np.isfinite(start) and np.isfinite(length)) or length <= 0 or start < 0:
        raise argparse.ArgumentTypeError(f"{text!r}: expected finite NM, START >= 0 s and LENGTH > 0 s")
    return nm, start, length


def _fields(text, n_min, n_max, form):
    parts = text.split(":")
    try:
        if not (n_min <= len(parts) <= n_max) or not parts[0].strip():
            raise ValueError
        nums = [float(p) for p in parts[1:]]
        if not all(abs(v) < float("inf") for v in nums):
            raise ValueError
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r}: expected {form} (finite numbers)") from None
    return parts[0].strip(), nums


def _sine(text):
    name, nums = _fields(text, 3, 4, "INPUT:AMP:HZ[:START]")
    return name, nums[0], nums[1], nums[2] if len(nums) > 2 else 0.0


def _step(text):
    name, nums = _fields(text, 3, 3, "INPUT:VALUE:START")
    return name, nums[0], nums[1]


def register(sub):
    p = sub.add_parser("simulate", help="nonlinear simulation from straight running", epilog=EXAMPLES,
                       formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--machine", required=True, metavar="NAME",
                   help="machine name (a file stem in config/machines, e.g. sl2001) or a path to a machine YAML file")
    p.add_argument("--speed", type=float, required=True, metavar="V", help="initial forward speed (m/s)")
    p.add_argument("--duration", type=float, default=2.0, metavar="T", help="simulated time (s, default 2)")
    p.add_argument("--step", type=float, default=1e-3, metavar="DT", help="RK4 step (s, default 0.001)")
    p.add_argument("--steer-pulse", type=_pulse, action="append", default=[], metavar="NM:START:LENGTH",
                   help="steer torque pulse (repeatable)")
    p.add_argument("--sine", type=_sine, action="append", default=[], metavar="INPUT:AMP:HZ[:START]",
                   help="add AMP*sin(2 pi HZ (t - START)) to INPUT from START (s, default 0; repeatable)")
    p.add_argument("--step-input", type=_step, action="append", default=[], metavar="INPUT:VALUE:START",
                   help="add VALUE to INPUT from START seconds on (repeatable)")
    p.add_argument("--input-table", metavar="CSV",
                   help="piecewise-linear inputs: header t,INPUT[,INPUT...], values added to the held inputs "
                        "(ends held)")
    p.add_argument("--road", metavar="KEY=VALUE,...",
                   help="a road under the wheels, sampled along the straight path at the speed (the keys of a "
                        "scenario's road block, e.g. type=iso8608,iso_class=B,seed=3 or type=sine,amplitude=0.01,"
                        "wavelength=5; docs/inputs.md)")
    p.add_argument("--out", metavar="FILE", help="write the run to FILE.npz or FILE.csv")
    p.add_argument("--json", action="store_true", help="print one JSON summary object")
    p.add_argument("--plot", metavar="FILE", help="write time histories (speed, roll, steer, yaw rate, tyre loads, F_check) as PNG, with a CSV of the plotted numbers beside it")
    p.set_defaults(func=run)


def _write(path, res, model):
    import numpy as np
    path = Path(path)
    taken = set(res.state_names) | set(res.input_names)
    outputs = {k: v for k, v in res.outputs.items() if k not in taken}
    if path.suffix == ".npz":
        arrays = {"t": res.t, "x": res.x, "state_names": np.array(res.state_names),
                  "inputs": res.inputs, "input_names": np.array(res.input_names),
                  "output_names": np.array(list(outputs)), "machine": np.array(model.name)}
        if outputs:
            arrays["outputs"] = np.column_stack([outputs[k] for k in outputs])
        np.savez(path, **arrays)
    elif path.suffix == ".csv":
        cols = ["t"] + list(res.state_names) + list(res.input_names) + list(outputs)
        data = np.column_stack([res.t, res.x, res.inputs] + [outputs[k] for k in outputs])
        np.savetxt(path, data, delimiter=",", header=",".join(cols), comments="", fmt="%.10g")
    else:
        raise ConfigError(f"--out {str(path)!r}: expected a file name ending in .npz or .csv")


def run(args):
    # the model and numpy load here, not at import: `cycle-sim --help` stays light
    import numpy as np

    from cycle_sim.model.dynamics import evaluate

    for opt, val in (("--speed", args.speed), ("--duration", args.duration), ("--step", args.step)):
        if not np.isfinite(val):
            raise ConfigError(f"{opt} {val}: expected a finite number")
    if args.duration <= 0 or args.step <= 0:
        raise ConfigError(f"--duration {args.duration:g} and --step {args.step:g}: expected positive seconds")
    if args.step > args.duration:
        raise ConfigError(f"--step {args.step:g} s is longer than --duration {args.duration:g} s")
    if args.out and Path(args.out).suffix not in (".npz", ".csv"):
        raise ConfigError(f"--out {args.out!r}: expected a file name ending in .npz or .csv")
    from cycle_sim.run.run import Run
    from cycle_sim.run.simulator import InitialCondition

    # the run object of the dynamics node and the offline loop: one exchange per RK4 step
    run = Run(args.machine, InitialCondition(args.speed, kind="straight"), dt=args.step,
              exchange_period=args.step, duration=args.duration, fast=_fast())
    model = run.model
    x0, base = run.sim.x0, run.sim.inputs0
    pulses = list(args.steer_pulse)
    if pulses and "steer_torque" not in model.inputs:
        raise ModelError(f"{model.name}: --steer-pulse needs an input named 'steer_torque' (inputs: {model.inputs})")
    from cycle_sim.run import inputs as schedules
    parts = [schedules.Pulse("steer_torque", nm, start, length) for nm, start, length in pulses]
    parts += [schedules.Sine(name, amp, hz, start) for name, amp, hz, start in args.sine]
    parts += [schedules.Step(name, value, start) for name, value, start in args.step_input]
    if args.input_table:
        parts += schedules.read_table(args.input_table)
    if args.road:
        from cycle_sim.world.road import make_profile
        road = make_profile(schedules.parse_road(args.road), "--road")
        road_parts = schedules.road_parts(model, x0, base, road, args.speed)
        if not road_parts:
            raise ModelError(f"{model.name}: --road needs wheels with a road input (the machine's wheels.road_input)")
        parts += road_parts
    # the inputs as data: evaluated in bulk and held per RK4 step in the compiled run
    schedule = schedules.Schedule(model.inputs, base, run.sim.dt, parts)

    from cycle_sim.model.jacobian import rk4_step_limit
    limit, fastest = rk4_step_limit(model, x0, base)
    if args.step > 0.9 * limit:
        print(f"cycle-sim simulate: warning: --step {args.step:g} s exceeds the RK4 stability limit {limit:.3g} s at the "
              f"start (fastest eigenvalue {abs(fastest):.0f} 1/s; at low speed the longitudinal tyre slip is stiff): "
              f"use --step {0.8 * limit:.2g} or less", file=sys.stderr)
    if run.kernel is not None:
        run.kernel._part("outs")        # start-up, as the RK4 part in Run(): loaded (or built) before the clock
    wall, cpu = time.perf_counter(), time.process_time()
    res, stopped, events = run.simulate(schedule)
    wall, cpu = time.perf_counter() - wall, time.process_time() - cpu
    for event in events:
        if not (stopped and event in stopped):       # the stop itself is said once, at the end
            print(f"cycle-sim simulate: warning: {event}", file=sys.stderr)
    x_end = res.x[-1]
    ev = evaluate(model, res.t[-1], x_end, res.inputs[-1])
    fwd = model.planar_cols[0]
    names = model.state_names
    final = {"speed_m_s": float(np.real(ev.u[fwd])),
             "roll_rad": float(x_end[names.index("roll")]) if "roll" in names else None,
             "steer_rad": float(x_end[names.index("steer")]) if "steer" in names else None}
    summary = {"machine": model.name, "speed_m_s": args.speed, "sim_seconds": float(res.t[-1]),
               "wall_seconds": wall, "realtime_factor": float(res.t[-1]) / wall if wall > 0 else None,
               "cpu_seconds": cpu, "realtime_factor_cpu": float(res.t[-1]) / cpu if cpu > 0 else None,
               "step_s": args.step, "steps": len(res.t) - 1, "final": final,
               "final_speed": final["speed_m_s"], "final_roll": final["roll_rad"], "final_steer": final["steer_rad"],
               "max_abs_roll_rad": float(np.max(np.abs(res.state("roll")))) if "roll" in names else None,
               "max_abs_steer_rad": float(np.max(np.abs(res.state("steer")))) if "steer" in names else None,
               "held_inputs": {nm: float(v) for nm, v in zip(model.inputs, base)},
               "suspension_events": events, "stopped": stopped}
    if args.out:
        _write(args.out, res, model)
        summary["out"] = str(args.out)
    if args.plot:
        from cycle_sim.run.plots import headless, write_time_history
        headless()
        write_time_history(res, args.plot, title=f"{model.name} from {args.speed:g} m/s")
        summary["plot"] = str(args.plot)
    if args.json:
        json.dump(summary, sys.stdout, indent=1)
        sys.stdout.write("\n")
    else:
        print(f"{model.name}: {summary['sim_seconds']:g} s simulated in {wall:.2f} s wall "
              f"({summary['realtime_factor']:.2f} x real time, RK4 step {args.step:g} s)")
        print(f"final speed {final['speed_m_s']:.4f} m/s, roll {final['roll_rad']:.3e} rad, steer {final['steer_rad']:.3e} rad")
        held = ", ".join(f"{k} = {v:.4g}" for k, v in summary["held_inputs"].items() if v)
        if held:
            print(f"held inputs: {held}")
        if args.out:
            print(f"wrote {args.out}")
    if stopped:
        print(f"cycle-sim simulate: {stopped} (the run up to there is kept{' in ' + str(args.out) if args.out else ''})",
              file=sys.stderr)
        return 1
    return 0


def _fast():
    """The compiled right-hand side unless CYCLE_SIM_FAST=0 asks for numpy."""
    import os

    return os.environ.get("CYCLE_SIM_FAST", "auto").strip().lower() not in ("0", "false", "no", "off")
