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
"""
from __future__ import annotations

import time
from typing import Any, Dict, List, Optional

import numpy as np

from cycle_sim.world.controllers import Controller
from cycle_sim.run import frames
from cycle_sim.world.road import RoadSurface, make_profile
from cycle_sim.run.run import Run
from cycle_sim.run.scenario import Scenario


def run_offline(sc: Scenario, duration: Optional[float] = None, stretches: bool = False) -> Dict[str, Any]:
    """Run ``sc`` for ``duration`` (default the scenario's) seconds; arrays per exchange.

    Pins CYCLE_SIM_FAST as the dynamics node does (``sc.fast``) while it runs.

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
        return _run_stretches(sc, duration) if stretches else _run(sc, duration)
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
            "stopped": stopped, "wall_seconds": time.perf_counter() - wall}


BLOCK = 50      # exchanges per block of outputs and checks


def _run_stretches(sc: Scenario, duration: Optional[float]) -> Dict[str, Any]:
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
            "suspension_events": events, "stopped": stopped, "wall_seconds": wall}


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
