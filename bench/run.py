"""All issue-9 and issue-19 performance figures in one run (prints, asserts nothing).

    python bench/run.py [--quick] [--no-graph] [--json FILE]

Prints the machine, Python and library versions, then every figure of issue 9
against its target, with the numpy path (CYCLE_SIM_FAST=0) measured in the
same run as the baseline of every speed-up claimed:

- right-hand side per machine: numpy, compiled (one ctypes call), compiled
  inside the C RK4 stepper; the SL2001 kernel's cold build time;
- pure model, SL2001, RK4 at 1 ms: simulated s per wall s (target >= 100);
- trim (< 50 ms), linearisation (< 20 ms), 1000-point Bode (< 50 ms),
  60-point root locus (< 1 s), SL2001 at 40 m/s as bench_analysis.py;
- full ROS graph in lockstep at a 1 kHz exchange, one process (>= 2x real
  time) and its peak memory (< 400 MB): from bench/bench_graph.py when it is
  there (else "not available"); the peak is the largest resident set of the
  benchmark's processes (ru_maxrss of the children);
- issue 19, through the commands in fresh processes: start-up (--help < 0.3 s,
  modes < 0.6 s), `cycle-sim simulate` 20 s at 1 ms (held, --steer-pulse,
  --road; >= 100x, the numpy path as the baseline), the manoeuvre and the
  offline thesis controllers (>= 50x), the ensemble (>= 150 000 steps/s) and
  the root loci against BicycleParameters (bench_sweeps.measure).

``margin`` is how many times better than the target a figure is (>= 1 meets
it).  ``--quick`` skips the slow numpy baselines of the analysis tasks.
"""
from __future__ import annotations

import argparse
import json
import os
import platform
import resource
import shutil
import subprocess
import sys
import tempfile
import time
from pathlib import Path

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE.parent))
sys.path.insert(0, str(HERE))

import numpy as np  # noqa: E402

from bench_analysis import best_of  # noqa: E402
from bench_core import timed  # noqa: E402


def versions():
    import scipy
    import yaml
    cpu = platform.processor() or platform.machine()
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                cpu = line.split(":", 1)[1].strip()
                break
    except OSError:
        pass
    cc = os.environ.get("CC") or "gcc"
    try:
        ccv = subprocess.run([cc, "--version"], capture_output=True, text=True).stdout.splitlines()[0]
    except (OSError, IndexError):
        ccv = f"{cc}: not found"
    try:
        rev = subprocess.run(["git", "-C", str(HERE.parent), "rev-parse", "--short", "HEAD"],
                             capture_output=True, text=True).stdout.strip()
    except OSError:
        rev = "?"
    cores = len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else os.cpu_count()
    load = " ".join(f"{v:.2f}" for v in os.getloadavg()) if hasattr(os, "getloadavg") else "?"
    return {"machine": f"{platform.node()} {platform.machine()}, {cpu}, {cores} cores usable (figures use one)",
            "load avg": f"{load} (1/5/15 min, at the start: other work on the machine slows every figure)",
            "os": platform.platform(), "python": platform.python_version(), "numpy": np.__version__,
            "scipy": scipy.__version__, "pyyaml": yaml.__version__, "compiler": ccv, "cycle_sim": rev}


ROWS = []


def row(section, name, value, unit, target=None, better="lower", baseline=None, note=""):
    """Record and print one figure; margin = how many times better than target."""
    margin = None
    if target is not None and value:
        margin = (target / value) if better == "lower" else (value / target)
    speedup = None
    if baseline is not None and value:
        speedup = (baseline / value) if better == "lower" else (value / baseline)
    ROWS.append({"section": section, "name": name, "value": value, "unit": unit, "target": target,
                 "better": better, "margin": margin, "baseline": baseline, "speedup": speedup, "note": note})
    tgt = "" if target is None else (f"{'<' if better == 'lower' else '>='} {target:g}")
    mg = "" if margin is None else f"{margin:8.2f} {'met' if margin >= 1 else 'NOT met'}"
    base = "" if baseline is None else f"numpy {baseline:.4g} -> x{speedup:.0f}"
    print(f"  {name:<46}{value:>12.4g} {unit:<10}{tgt:>10}  {mg:<16} {base} {note}")


def with_mode(mode, fn):
    old = os.environ.get("CYCLE_SIM_FAST")
    os.environ["CYCLE_SIM_FAST"] = mode
    try:
        return fn()
    finally:
        if old is None:
            os.environ.pop("CYCLE_SIM_FAST", None)
        else:
            os.environ["CYCLE_SIM_FAST"] = old


def kernel_build():
    """Cold build of the SL2001 kernel parts in an empty cache."""
    from cycle_sim.model import compiled
    from cycle_sim.model.machine import load_machine

    print("kernel build (SL2001, empty cache: trace + generate + compile)")
    with tempfile.TemporaryDirectory() as tmp:
        old = os.environ.get("CYCLE_SIM_CACHE")
        os.environ["CYCLE_SIM_CACHE"] = tmp
        try:
            model = load_machine("sl2001")
            t0 = time.perf_counter()
            g, xdot, _, _ = compiled.trace_model(model, outputs=False)
            t_trace = time.perf_counter() - t0
            row("build", f"trace ({len(g.nodes)} graph nodes)", t_trace, "s")
            kern = compiled.compile_rhs(model, parts=())
            for part in ("rhs", "outs", "cs"):
                t0 = time.perf_counter()
                kern._part(part)
                row("build", f"part {part!r} ({' '.join(compiled.PART_FLAGS[part])})", time.perf_counter() - t0, "s")
            t0 = time.perf_counter()
            compiled.compile_rhs(load_machine("sl2001"))
            row("build", "warm load from the cache (new model object)", time.perf_counter() - t0, "s")
        finally:
            if old is None:
                os.environ.pop("CYCLE_SIM_CACHE", None)
            else:
                os.environ["CYCLE_SIM_CACHE"] = old


def rhs_table():
    from cycle_sim.model.compiled import compile_rhs
    from cycle_sim.model.dynamics import evaluate
    from cycle_sim.model.equilibrium import operating_state
    from cycle_sim.model.operating import model_at_speed

    print("right-hand side, us per evaluation (numpy = baseline; 'in RK4' = inside the C stepper)")
    for name, v in (("sharp1971", 6.1538), ("sharp1994", 40.0), ("whipple_benchmark", 5.0), ("sl2001", 13.0),
                    ("sl2001_mf", 13.0), ("gsxr1000", 13.0)):
        try:
            model = model_at_speed(name, v)
        except Exception as err:  # a machine being edited: report, go on
            print(f"  {name}: cannot load ({err})")
            continue
        x, u = operating_state(model, v)
        t_np = timed(lambda: evaluate(model, 0.0, x, u), 0.3)
        try:
            kern = compile_rhs(model)
        except Exception as err:
            print(f"  {name}: not compiled ({err})")
            continue
        t_call = timed(lambda: kern(0.0, x, u), 0.3)
        t_rk = best_of(lambda: kern.rk4(0.0, x, 1e-3, u, 500), 7) / 2000
        row("rhs", f"{name}: numpy", t_np * 1e6, "us")
        row("rhs", f"{name}: compiled, one call from Python", t_call * 1e6, "us", baseline=t_np * 1e6)
        target = 2.5 if name == "sl2001" else None
        row("rhs", f"{name}: compiled, in RK4", t_rk * 1e6, "us", target=target, baseline=t_np * 1e6)


def pure_model():
    from cycle_sim.model.compiled import compile_rhs
    from cycle_sim.model.equilibrium import straight_running
    from cycle_sim.model.integrate import simulate
    from cycle_sim.model.machine import load_machine

    print("pure model, SL2001 at 13 m/s, RK4 at 1 ms (simulated s per wall s)")
    model = load_machine("sl2001")
    s = straight_running(model, 13.0)
    compile_rhs(model, parts=("rhs", "outs"))
    dur_np = 0.2
    t0 = time.perf_counter()
    simulate(model, s.x, dur_np, dt=1e-3, inputs=s.inputs, outputs=False, fast=False)
    base = dur_np / (time.perf_counter() - t0)
    row("sim", "numpy, outputs off", base, "sim s/s", target=100, better="higher")
    dur = 5.0
    w = best_of(lambda: simulate(model, s.x, dur, dt=1e-3, inputs=s.inputs, outputs=False, fast=True), 3)
    row("sim", "compiled, outputs off (constant inputs)", dur / w, "sim s/s",
        target=100, better="higher", baseline=base, note="(best of 3 x 5 s)")
    f = lambda t, x: s.inputs          # a callable: Python between steps, as a controller loop
    w = best_of(lambda: simulate(model, s.x, 2.0, dt=1e-3, inputs=f, outputs=False, fast=True), 3)
    row("sim", "compiled, callable inputs (per-step Python)", 2.0 / w, "sim s/s",
        target=100, better="higher", baseline=base)
    w = best_of(lambda: simulate(model, s.x, 2.0, dt=1e-3, inputs=s.inputs, outputs=True, fast=True), 3)
    row("sim", "compiled, every output recorded every step", 2.0 / w, "sim s/s",
        target=100, better="higher", baseline=base)


def analysis(quick):
    from cycle_analysis.bode import response
    from cycle_analysis.linearisation import linearise
    from cycle_analysis.rootlocus import root_locus
    from cycle_sim.model.trim import trim
    from cycle_sim.model.compiled import compile_rhs
    from cycle_sim.model.equilibrium import operating_state
    from cycle_sim.model.operating import model_at_speed

    print("analysis, SL2001 at 40 m/s (numpy = CYCLE_SIM_FAST=0; fast = cached kernels, CYCLE_SIM_FAST unset)")
    speed = 40.0
    model = model_at_speed("sl2001", speed)
    compile_rhs(model, parts=("rhs", "outs", "cs"))      # the cache as a user has it after one run
    x0, u0 = operating_state(model, speed)
    out = "steer"
    lin = linearise(model, x0, u0, outputs=[out])
    w = np.linspace(1, 100, 1000)
    tasks = [
        ("trim, straight running (Newton)", lambda: operating_state(model, speed), 0.05, 3),
        ("trim, 30 deg cornering (continuation)",
         lambda: trim(model, speed, np.radians(30), x_guess=x0, inputs_guess=u0), 0.05, 1),
        ("linearisation (complex step)", lambda: linearise(model, x0, u0, outputs=[out]), 0.02, 3),
        ("1000-point Bode", lambda: response(lin, model.inputs[0], out, w), 0.05, 3),
        ("60-point root locus", lambda: root_locus("sl2001", np.linspace(5, 60, 60)), 1.0, 1),
    ]
    for name, fn, target, rep in tasks:
        base = None
        if not quick or target < 0.5:
            base = with_mode("0", lambda: best_of(fn, rep))
        with_mode("auto", fn)       # warm (imports, caches)
        t = with_mode("auto", lambda: best_of(fn, max(rep, 3)))
        row("analysis", name, t, "s", target=target, baseline=base)


def graph(skip):
    print("full ROS graph (bench/bench_graph.py)")
    script = HERE / "bench_graph.py"
    if skip or not script.is_file():
        print("  not available" + (" (--no-graph)" if skip and script.is_file() else ""))
        ROWS.append({"section": "graph", "name": "ROS graph", "value": None, "note": "not available"})
        return
    # its own ROS domain (as bench_recorder.py): another graph on the machine would otherwise be refused
    env = dict(os.environ, ROS_DOMAIN_ID=os.environ.get("ROS_DOMAIN_ID", "232"))
    proc = subprocess.run([sys.executable, str(script), "--json", "--duration", "1.0"], capture_output=True,
                          text=True, timeout=900, env=env)
    peak_mb = resource.getrusage(resource.RUSAGE_CHILDREN).ru_maxrss / 1024.0
    try:
        rows = json.loads(proc.stdout[proc.stdout.index("["):])
    except ValueError:
        print(f"  not available (bench_graph.py exit {proc.returncode}: {proc.stderr.strip()[-300:]})")
        ROWS.append({"section": "graph", "name": "ROS graph", "value": None, "note": "failed"})
        return
    for r in rows:
        if r["how"].startswith("no ROS"):
            continue
        rhs = r.get("rhs", "")
        # issue 19: 2x at a 1 kHz exchange in both forms (one process, one process per node)
        target = 2.0 if (r["case"].startswith("1 kHz exchange") and rhs == "compiled"
                         and r["how"] in ("one process", "one process per node")) else None
        base = next((b["sim_per_wall"] for b in rows if b["case"] == r["case"] and b.get("rhs", "") == rhs
                     and b["how"].startswith("no ROS")), None)
        row("graph", f"{r['case']}, {rhs} RHS, {r['how']}", r["sim_per_wall"], "sim s/s", target=target,
            better="higher", note=f"(no-ROS loop: {base:.3g} sim s/s)" if base else "")
    row("graph", "peak memory (largest process)", peak_mb, "MB", target=400.0,
        note="(max resident set over the benchmark's processes)")


def issue19(repeats=3, root=None):
    """Issue 19: the figures where users meet them, through the commands (fresh
    processes; the commands' JSON gives the run's own time, the process wall
    time is printed beside it).  ``root``: another checkout whose commands are
    timed (a before/after in one session); the sweeps always run here."""
    from bench_riders import once

    root = str(root or HERE.parent)
    print(f"issue 19: through the commands of {root} (best of {repeats} fresh processes)")

    def best(argv, key="loop"):
        once(root, argv)        # warm-up: kernels and rider gains cached, as after a user's first run
        runs = [r for r in (once(root, argv) for _ in range(repeats)) if r is not None]
        if not runs:
            return None
        return max(runs, key=lambda r: r[key] or 0.0)

    for name, argv, target in (("cycle-analysis --help", ["-m", "cycle_analysis.cli", "--help"], 0.3),
                               ("cycle-sim --help", ["-m", "cycle_sim.cli.main", "--help"], 0.3),
                               ("cycle-analysis modes --machine sl2001 --speed 13",
                                ["-m", "cycle_analysis.cli", "modes", "--machine", "sl2001", "--speed", "13"], 0.6)):
        walls = []
        for _ in range(max(repeats, 5)):
            t0 = time.perf_counter()
            subprocess.run([sys.executable, *argv], cwd=root, capture_output=True,
                           env=dict(os.environ, PYTHONPATH=root))
            walls.append(time.perf_counter() - t0)
        row("issue19", f"start-up: {name}", min(walls), "s", target=target)
    sim = ["simulate", "--machine", "sl2001", "--speed", "13", "--duration", "20", "--step", "0.001", "--json"]
    base = with_mode("0", lambda: once(root, sim[:5] + ["--duration", "0.2", "--step", "0.001", "--json"]))
    base_x = base["loop"] if base else None
    for name, extra in (("held inputs", []), ("--steer-pulse 10:0.1:0.02", ["--steer-pulse", "10:0.1:0.02"]),
                        ("--road type=iso8608,iso_class=B", ["--road", "type=iso8608,iso_class=B"])):
        r = best(sim + extra)
        if r:
            row("issue19", f"simulate 20 s, {name}", r["loop"], "x real", target=100 if "road" not in name else None,
                better="higher", baseline=base_x, note=f"(process wall {r['wall']:.2f} s: {r['sim'] / r['wall']:.0f}x)")
    for name, argv in (("manoeuvre double_lane_change --speed 15", ["manoeuvre", "double_lane_change", "--speed", "15",
                                                                    "--json"]),
                       ("run cornering_13_pitch --offline --step 0.001",
                        ["run", "cornering_13_pitch", "--offline", "--step", "0.001", "--json"])):
        r = best(argv)
        if r:
            row("issue19", name, r["loop"], "x real", target=50, better="higher",
                note=f"(process wall {r['wall']:.2f} s: {r['sim'] / r['wall']:.0f}x)")
    ens = ["ensemble", "--machine", "sl2001", "--speed", "13", "--count", "200", "--duration", "5",
           "--perturb", "roll=0.01", "--seed", "1", "--json"]
    rates = []
    for _ in range(repeats):
        p = subprocess.run([sys.executable, "-m", "cycle_sim.cli.main", *ens], cwd=root, capture_output=True,
                           text=True, env=dict(os.environ, PYTHONPATH=root))
        if p.returncode == 0:
            js = json.loads(p.stdout)
            rates.append((js["steps_per_second"], js["steps_per_cpu_second"]))
    if rates:
        wall_rate, cpu_rate = max(rates)
        row("issue19", "ensemble 200 x 5 s, steps per wall s", wall_rate, "steps/s", target=150000, better="higher",
            note=f"(per CPU s {cpu_rate:,.0f})")
    try:
        from bench_sweeps import measure as sweeps
    except ImportError:
        sweeps = None
    if root != str(HERE.parent):
        sweeps = None          # in-process: this checkout's code only
    if sweeps is not None:
        for r in sweeps(repeats):
            row("issue19", r["name"], r["value"], r["unit"], target=r.get("target"), baseline=r.get("baseline"),
                note=r.get("note", ""))


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="skip the slow numpy baselines of the analysis tasks")
    ap.add_argument("--no-graph", action="store_true", help="skip the ROS graph benchmark")
    ap.add_argument("--json", metavar="FILE", help="also write every figure as JSON")
    ap.add_argument("--issue19", action="store_true", help="only the issue-19 section")
    ap.add_argument("--root", metavar="CHECKOUT", help="with --issue19: time another checkout's commands")
    ap.add_argument("--repeat", type=int, default=3, help="fresh processes per command figure (best of N)")
    args = ap.parse_args(argv)
    if args.issue19:
        issue19(args.repeat, args.root)
        if args.json:
            Path(args.json).write_text(json.dumps({"environment": versions(), "figures": ROWS}, indent=1))
        return 0
    info = versions()
    for k, v in info.items():
        print(f"{k:>10}: {v}")
    print(f"  {'figure':<46}{'value':>12} {'unit':<10}{'target':>10}  {'margin':<16} baseline")
    graph(args.no_graph)        # first: its peak memory is then not mixed with this process's children
    kernel_build()
    rhs_table()
    pure_model()
    analysis(args.quick)
    issue19(args.repeat)
    if args.json:
        Path(args.json).write_text(json.dumps({"environment": info, "figures": ROWS}, indent=1))
    return 0


if __name__ == "__main__":
    sys.exit(main())
