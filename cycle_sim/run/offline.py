"""A scenario's lockstep loop without ROS: the same plain classes, called in the
order the nodes call them (dynamics request -> controller and road answers ->
outputs -> integration), with the same conversions (frames.TopicView, the
road node's quaternion round trip).  The graph in lockstep mode therefore
records exactly the arrays this loop returns (tests/test_ros_graph.py
checks it), and this loop is the quick way to try gains or a road.

``stretches=True`` (``cycle-sim run SCENARIO --offline``) gives the same
arrays faster: the thesis controllers still update once per exchange in
Python, their inputs held over a compiled RK4 stretch (``kernel.rk4`` of the
exchange's substeps), but what no controller needs is left out of the loop:
the outputs are evaluated in blocks of exchanges (one C call each), the
suspension checks run on those rows in order (the run is cut at the same
exchange), and a flat road is not queried (its heights are zero).
tests/test_offline_stretches.py checks it against the loop above to 1e-10.

When the controller is the thesis's (speed PI, lean PID, excitations) and the
road a closed form (flat, sine, bump, step, incline), ``stretches=True`` runs
the whole loop in C instead (part "loop" of the kernel, built by the setup
step or on first use, ``compiled=``): controllers, the road at the traced
contact points and RK4 per exchange in one call per chunk of exchanges,
recording states, inputs, commands and heights; the outputs and suspension
checks then run on each chunk's rows as above.  ISO 8608 and csv roads, and
riders, keep the Python stretches.  tests/test_compiled_loop.py checks it
against the reference loop to 1e-10.
"""
from __future__ import annotations

import math
import time
from typing import Any, Dict, List, Optional

import numpy as np

from cycle_sim.world.controllers import Controller
from cycle_sim.run import frames
from cycle_sim.world.road import RoadSurface, make_profile
from cycle_sim.run.run import Run
from cycle_sim.run.scenario import Scenario


def run_offline(sc: Scenario, duration: Optional[float] = None, stretches: bool = False,
                compiled: Optional[bool] = None) -> Dict[str, Any]:
    """Run ``sc`` for ``duration`` (default the scenario's) seconds; arrays per exchange.

    Pins CYCLE_SIM_FAST as the dynamics node does (``sc.fast``) while it runs.
    ``compiled`` (with ``stretches``): the whole run in the compiled loop
    (part "loop") when the controller and road have a C form: True builds
    the part if needed, False never uses it, None (default) uses it when it
    is cached or the run has at least LOOP_AUTO_EXCHANGES exchanges (a
    build costs several seconds).  'loop' in the result says which path ran.

    Returns {'time', 'state' (n, 1 + states) as /cycle/state, 'outputs' as
    /cycle/outputs, 'cmd' [dict], 'road' (n, wheels) heights, 'state_names',
    'output_names', 'suspension_events', 'stopped' (the suspension stop that ended
    the run early, as the dynamics node stops there, or None), 'wall_seconds'}.
    """
    import os

    from cycle_sim.errors import ConfigError

    if duration is not None and not duration > 0:
        raise ConfigError(f"run_offline duration {duration!r}: expected > 0 s")
    saved = os.environ.get("CYCLE_SIM_FAST")
    try:
        return _run_stretches(sc, duration, compiled) if stretches else _run(sc, duration)
    finally:                              # the caller's process keeps its own setting
        if saved is None:
            os.environ.pop("CYCLE_SIM_FAST", None)
        else:
            os.environ["CYCLE_SIM_FAST"] = saved


def _run(sc: Scenario, duration: Optional[float]) -> Dict[str, Any]:
    run = Run.from_scenario(sc, duration)       # the dynamics node's start-up, the same object
    sim, view = run.sim, run.view
    initial = view.inputs_to_topic(sim.inputs0)
    initial.update(speed=float(sc.initial.speed), roll=float(sc.initial.roll))
    ctl = Controller(sc.controller, initial) if sc.controller is not None else None
    surface = RoadSurface(make_profile(sc.road), sc.road["coordinate"])
    states: List[List[float]] = []
    outputs: List[List[float]] = []
    cmds: List[Dict[str, float]] = []
    roads: List[List[float]] = []
    commands: Dict[str, float] = {}
    events: List[str] = []
    stopped: Optional[str] = None
    wall = time.perf_counter()
    while True:
        state = view.state(sim.t, sim.x)
        states.append(state)
        poses = view.contacts(sim.contact_geometry())
        # as the road node: the points and headings of the contact frames, scalar math
        heights, _ = surface.query_lists([p.tolist() for p, _ in poses], [frames.heading(q) for _, q in poses],
                                         sim.t_ns)
        heights = [float(h) for h in heights]
        roads.append(heights)
        if ctl is not None:
            t = float(state[0])
            cmd = ctl.command(t, dict(zip(view.state_names, state)))
            cmds.append(cmd)
            commands = view.inputs_to_model(cmd)
        u = run.inputs(commands, heights)
        ev = run.evaluate(u)
        outputs.append(view.outputs(sim.t, u, ev.outputs))
        stop, new = run.check(ev.outputs)          # the node's suspension stop, at the same exchange
        events += new
        if stop is not None:
            stopped = stop
            break
        if run.complete:
            break
        run.advance(u, ev)
    return {"time": np.array([s[0] for s in states]), "state": np.array(states), "outputs": np.array(outputs),
            "cmd": cmds, "road": np.array(roads), "state_names": view.state_names,
            "output_names": view.output_names, "initial": run.initial_info, "suspension_events": events,
            "stopped": stopped, "wall_seconds": time.perf_counter() - wall, "loop": "python"}


BLOCK = 50      # exchanges per block of outputs and checks


def _run_stretches(sc: Scenario, duration: Optional[float], compiled: Optional[bool] = None) -> Dict[str, Any]:
    """run_offline's arrays, the controller between compiled stretches (module doc)."""
    run = Run.from_scenario(sc, duration)
    sim, view, kernel = run.sim, run.view, run.kernel
    if kernel is None or run.n_exchanges is None:      # the numpy path: the reference loop is the fast one
        return _run(sc, duration)
    model = sim.model
    initial = view.inputs_to_topic(sim.inputs0)
    initial.update(speed=float(sc.initial.speed), roll=float(sc.initial.roll))
    ctl = Controller(sc.controller, initial) if sc.controller is not None else None
    surface = RoadSurface(make_profile(sc.road), sc.road["coordinate"])
    flat = type(surface.profile).__name__ == "RoadProfile"      # h = 0 everywhere: no query needed
    if compiled is not False:
        plan = _loop_plan(run, ctl, surface)
        if plan is not None and _loop_available(run, compiled):
            return _run_loop(run, ctl, plan)
    # the controller reads a few states by name (topic signs): only those are converted
    need = [] if ctl is None else ctl.required_states()
    cols = [(nm, model.state_names.index(nm), float(view.state_signs[model.state_names.index(nm)]))
            for nm in need if nm in model.state_names]
    n = run.n_exchanges + 1
    nw = len(model.wheels)
    X = np.empty((n, model.n_states))
    U = np.empty((n, len(model.inputs)))
    roads = np.zeros((n, nw))
    cmds: List[Dict[str, float]] = []
    commands: Dict[str, float] = {}
    events: List[str] = []
    stopped: Optional[str] = None
    kern_outs = None
    zero_heights = [0.0] * nw
    from cycle_sim.model.poses import BODY_SIZE, WHEEL_SIZE
    k0 = BODY_SIZE * len(model.bodies) + 3
    wheel_rows = np.array([[k0 + WHEEL_SIZE * w + j for j in range(3)] for w in range(nw)])
    flip = np.array([1.0, -1.0, -1.0])
    no_heading = np.zeros((nw, 3))
    # commands (topic signs, by input name) straight into the inputs vector: (index, sign) per name
    slots = {nm: (i, float(sg)) for i, (nm, sg) in enumerate(zip(model.inputs, view.input_signs))}
    road_slots = [(i, j) for i, j in enumerate(sim.road_index) if j is not None]
    x = sim.x.copy()
    inputs_cache = None
    u0 = sim.inputs0
    u_prev = sim.inputs0.copy()          # the poses take the inputs applied before (Simulator.inputs)
    exchange_ns, substeps, h = sim.exchange_ns, sim.substeps, sim.dt
    wall = time.perf_counter()
    k = 0
    checked = 0
    last = n - 1
    while True:
        t = k * exchange_ns / 1e9
        X[k] = x
        if flat:
            heights = zero_heights
        else:
            # the contact points at (t_k, x_k) with the inputs applied before (as Simulator.poses), in
            # REP-103 (C = diag(1, -1, -1)); the road's coordinate needs the points only, not the headings
            vec = kernel.poses(x, u_prev)
            points = vec[wheel_rows] * flip
            s_road, _ = surface.coordinates(points, no_heading, k * exchange_ns)
            heights = np.asarray(surface.profile.height(s_road), dtype=float).reshape(-1).tolist()
            roads[k] = heights
        if ctl is not None:
            cmd = ctl.command(t, {nm: sign * float(x[i]) for nm, i, sign in cols})
            cmds.append(cmd)
            if cmd.keys() <= slots.keys():
                u = u0.copy()
                for nm, value in cmd.items():
                    i, sg = slots[nm]
                    u[i] = float(value) * sg
                for i, j in road_slots:
                    u[j] = float(heights[i])
            else:       # an unknown input: compose_inputs names it
                u = sim.compose_inputs(view.inputs_to_model(cmd), heights)
        elif inputs_cache is None or not flat:
            u = inputs_cache = sim.compose_inputs(commands, heights)
        U[k] = u
        u_prev = u
        if k + 1 - checked >= BLOCK or k == last:
            kern_outs, stop = _check_rows(run, view, X, U, checked, k + 1, exchange_ns, events, kern_outs)
            if stop is not None:
                stopped, k = stop[0], stop[1]
                break
            checked = k + 1
        if k == last:
            break
        x_new, status, done = kernel.rk4(t, x, h, u, substeps)
        if status != 0:
            t_fail = (k * exchange_ns + done * sim.step_ns) / 1e9
            from cycle_sim.errors import NumericalError
            raise NumericalError(f"{model.name}: {'singular matrix' if status == 1 else 'non-finite state'} "
                                 f"in the compiled right-hand side at t = {t_fail:.6g} s: the run stopped there")
        x = x_new
        k += 1
    m = k + 1
    wall = time.perf_counter() - wall
    T = np.arange(m) * exchange_ns / 1e9
    state = np.column_stack([T, X[:m] * view._ssign])
    outputs = _topic_outputs(view, model, T, U[:m], kern_outs[1][:m], kern_outs[0])
    sim.x, sim.k = x, k
    return {"time": T, "state": state, "outputs": outputs, "cmd": cmds[:m], "road": roads[:m],
            "state_names": view.state_names, "output_names": view.output_names, "initial": run.initial_info,
            "suspension_events": events, "stopped": stopped, "wall_seconds": wall, "loop": "stretches"}


# ---------------------------------------------------------------------------
# the whole run in C (part "loop", cycle_sim/model/codegen/loop_c.py)

# 'auto': build the loop part (a compile of several seconds, like the rhs part's) for runs of at least
# this many exchanges; the Python stretches cost about 70 us more per exchange (bench/README.md), so
# a build repays itself after about 50 000 exchanges (rent or buy); the setup step builds it anyway
LOOP_AUTO_EXCHANGES = 50000
LOOP_CHUNK_STEPS = 2000     # RK4 steps per C call: outputs and travel checks after each (a stop cuts there)


def _loop_plan(run, ctl, surface):
    """(P, I, M, command names) of the compiled loop for this run, or None when
    the controller or road has no C form (a rider, an ISO 8608 or csv road, a
    command or state the model does not have)."""
    from cycle_sim.model.codegen import loop_c
    from cycle_sim.world import road as rd

    model, view, sim = run.sim.model, run.view, run.sim
    prof = surface.profile
    kinds = {rd.RoadProfile: "flat", rd.Incline: "incline", rd.Sine: "sine", rd.Bump: "bump", rd.Step: "step"}
    kind = kinds.get(type(prof))
    nw = len(model.wheels)
    if kind is None or nw > 8:
        return None
    p = dict.fromkeys(loop_c.P_NAMES, 0.0)
    i = dict.fromkeys(loop_c.I_NAMES, -1)
    p["road_kind"] = float(loop_c.ROAD_KINDS.index(kind))
    p["r_coord_x"] = 1.0 if surface.coordinate == "x" else 0.0
    p["r_start"] = float(getattr(prof, "start", 0.0))
    if kind == "incline":
        p["r_tan"] = math.tan(prof.angle)          # Python's tan, as Incline.height takes it
    elif kind == "sine":
        p["r_amp"], p["r_wavelength"] = float(prof.amplitude), float(prof.wavelength)
    elif kind in ("bump", "step"):
        p["r_height"], p["r_length"] = float(prof.height_m), float(prof.length)
    names: List[str] = []
    if ctl is not None:
        spec = ctl.spec
        sp, ln, ex = ctl.speed, ctl.lean, ctl.excitation
        states = model.state_names
        if any(nm not in states for nm in ctl.required_states()):
            return None
        col = lambda nm: names.index(nm) if nm in names else (names.append(nm) or len(names) - 1)
        sign = lambda nm: float(view.state_signs[states.index(nm)])
        if sp is not None:
            p.update(sp_on=1.0, v0=sp.v_initial, acc=sp.acceleration, ramp_start=sp.ramp_start,
                     v_ref_min=sp.v_ref_min, s_kp=sp.kp, s_ki=sp.ki, split=sp.brake_split, s_ff=sp.feedforward,
                     s_max=sp.max_torque, sgn_speed=sign(spec["speed"]["speed_state"]))
            i["i_speed"] = states.index(spec["speed"]["speed_state"])
            i["c_rear"], i["c_front"] = col(spec["speed"]["rear_input"]), col(spec["speed"]["front_input"])
            if i["c_rear"] == i["c_front"]:
                return None              # one input for both: the dict keeps the front moment; left to Python
        if ln is not None:
            p.update(ln_on=1.0, roll_ref=ln.roll_ref, l_kp=ln.kp, l_ki=ln.ki, l_kd=ln.kd, l_ff=ln.feedforward,
                     l_max=ln.max_torque, sgn_roll=sign(spec["lean"]["roll_state"]),
                     sgn_rate=sign(spec["lean"]["roll_rate_state"]))
            i["i_roll"] = states.index(spec["lean"]["roll_state"])
            i["i_rate"] = states.index(spec["lean"]["roll_rate_state"])
            if spec["lean"]["steer_input"] in names:
                return None              # the steer command overwrites a speed one: left to Python
            i["c_steer"] = col(spec["lean"]["steer_input"])
        if ex.kind != "none":
            p.update(ex_kind=float(loop_c.EXCITATION_KINDS.index(ex.kind)), ex_amp=ex.amplitude, ex_start=ex.start,
                     ex_dur=ex.duration, ex_f0=ex.frequency, ex_f1=ex.frequency_end,
                     ex_base=float(ctl.initial.get(ex.input, 0.0)))
            i["c_ex"] = col(ex.input)
    if any(nm not in model.inputs for nm in names):
        return None                      # compose_inputs names the unknown input
    i["nw"], i["nc"] = nw, len(names)
    slots = [model.inputs.index(nm) for nm in names]
    signs = [float(view.input_signs[j]) for j in slots]
    road_slots = [-1 if j is None else j for j in sim.road_index]
    P = np.array([float(p[k]) for k in loop_c.P_NAMES] + signs, dtype=float)
    I = np.array([int(i[k]) for k in loop_c.I_NAMES] + slots + road_slots, dtype=np.intc)
    M = np.zeros(len(loop_c.M_NAMES) + 3 * nw)
    return P, I, M, names


def _loop_available(run, compiled):
    from cycle_sim.model.codegen.tracer import TracingError
    from cycle_sim.model.compiled import CompileError, _warn_once

    kernel = run.kernel
    build = bool(compiled) or run.n_exchanges >= LOOP_AUTO_EXCHANGES
    try:
        return kernel.loop_ready(build=build)
    except (TracingError, CompileError, OSError) as err:
        _warn_once(f"cycle_sim: compiled lockstep loop unavailable ({err}); the controllers run in Python")
        return False


def _run_loop(run, ctl, plan) -> Dict[str, Any]:
    """run_offline's arrays from the compiled loop: chunks of exchanges in C, the
    outputs of each chunk in one call and the travel checks on them (a stop
    cuts the run at the same exchange as the reference loop)."""
    from cycle_sim.errors import NumericalError

    sim, view, kernel, model = run.sim, run.view, run.kernel, run.sim.model
    P, I, M, names = plan
    n = run.n_exchanges + 1
    last = n - 1
    exchange_ns, substeps, h = sim.exchange_ns, sim.substeps, sim.dt
    X = np.empty((n, model.n_states))
    U = np.empty((n, len(model.inputs)))
    CMD = np.empty((n, len(names)))
    RD = np.empty((n, len(model.wheels)))
    T = np.arange(n, dtype=np.int64) * exchange_ns / 1e9
    x = sim.x.copy()
    u0 = np.ascontiguousarray(sim.inputs0, dtype=float)
    u_prev = u0.copy()                    # the poses take the inputs applied before (Simulator.inputs)
    chunk = max(1, LOOP_CHUNK_STEPS // substeps)
    events: List[str] = []
    stopped: Optional[str] = None
    Y = out_names = None
    wall = time.perf_counter()
    a = 0
    while True:
        b = min(a + chunk, n)
        status, rows, done = kernel.loop(P, I, M, x, u_prev, u0, a, b - a, last, exchange_ns, h, substeps,
                                         X[a:b], U[a:b], CMD[a:b], RD[a:b])
        hi = a + rows
        out_names, Yc = kernel.outputs_rows(T[a:hi], X[a:hi], U[a:hi])
        if Y is None:
            Y = np.empty((n, len(out_names)))
        Y[a:hi] = Yc
        end, stop, new = run.travel.scan(T[a:hi], {nm: Yc[:, j] for j, nm in enumerate(out_names)})
        events += new
        if end is not None:
            stopped, m = stop, a + end + 1
            break
        if status != 0:
            t_fail = ((hi - 1) * exchange_ns + done * sim.step_ns) / 1e9
            raise NumericalError(f"{model.name}: {'singular matrix' if status == 1 else 'non-finite state'} "
                                 f"in the compiled right-hand side at t = {t_fail:.6g} s: the run stopped there")
        if hi >= n:
            m = n
            break
        a = hi
    cmds = [dict(zip(names, row)) for row in CMD[:m].tolist()] if ctl is not None else []
    wall = time.perf_counter() - wall
    state = np.column_stack([T[:m], X[:m] * view._ssign])
    outputs = _topic_outputs(view, model, T[:m], U[:m], Y[:m], out_names)
    sim.x, sim.k = X[m - 1].copy(), m - 1
    return {"time": T[:m].copy(), "state": state, "outputs": outputs, "cmd": cmds, "road": RD[:m].copy(),
            "state_names": view.state_names, "output_names": view.output_names, "initial": run.initial_info,
            "suspension_events": events, "stopped": stopped, "wall_seconds": wall, "loop": "compiled"}


def _check_rows(run, view, X, U, a, b, exchange_ns, events, acc):
    """Outputs of exchanges a..b-1 (one C call), the travel checks on them in order:
    (accumulated (names, rows), (stop reason, exchange) or None)."""
    names, Y = run.kernel.outputs_rows(np.arange(a, b) * exchange_ns / 1e9, X[a:b], U[a:b])
    if acc is None:
        acc = (names, np.empty((len(X), len(names))))
    acc[1][a:b] = Y
    keys = [(tr.key, names.index(tr.key)) for tr in run.travel.tracks if tr.key in names]
    for j in range(b - a):
        stop, new = run.travel.step({key: Y[j, c] for key, c in keys}, (a + j) * exchange_ns / 1e9)
        events += new
        if stop is not None:
            return acc, (stop, a + j)
    return acc, None


def _topic_outputs(view, model, T, U, Y, names):
    """/cycle/outputs rows as TopicView.outputs makes them (inputs win over outputs of the same name)."""
    out = np.full((len(T), len(view.output_keys)), np.nan)
    for j, key in enumerate(view.output_keys):
        if key in model.inputs:
            out[:, j] = U[:, model.inputs.index(key)]
        elif key in names:
            out[:, j] = Y[:, names.index(key)]
    return np.column_stack([T, out * view._osign])
