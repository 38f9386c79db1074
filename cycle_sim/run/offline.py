"""A scenario's lockstep loop without ROS: the same plain classes, called in the
order the nodes call them (dynamics request -> controller and road answers ->
outputs -> integration), with the same conversions (frames.TopicView, the
road node's quaternion round trip).  The graph in lockstep mode therefore
records exactly the arrays this loop returns (tests/test_ros_graph.py
checks it), and this loop is the quick way to try gains or a road.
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


def run_offline(sc: Scenario, duration: Optional[float] = None) -> Dict[str, Any]:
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
        return _run(sc, duration)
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
