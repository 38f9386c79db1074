"""Operating points: a machine at a speed, and its straight-running state.

Machines whose listing prescribes the forward speed as a parameter (the
Sharp models' ``vu``, which also sets their aerodynamically loaded tyre
coefficients) declare it as ``operating_point.speed_parameter``; for them a
new speed means a model rebuilt with that parameter.
"""
from __future__ import annotations

import numpy as np

from cycle_sim.errors import ModelError
from cycle_sim.model.machine import build_model, load_description


def model_at_speed(machine, speed, overrides=None, edits=None, incline=0.0):
    """Model of ``machine`` (name, path or description dict) at forward speed ``speed``.

    ``incline`` (rad, uphill positive) tilts gravity in the x-z plane; the
    heading then matters (yaw is no longer ignorable).
    """
    import copy

    if isinstance(machine, dict):
        desc, source = machine, machine.get("name", "<machine>")
    else:
        desc, source = load_description(machine)
    if edits is not None:
        desc = copy.deepcopy(desc)
        edits(desc)
    overrides = dict(overrides or {})
    model = build_model(desc, source=source, overrides=overrides)
    check_speed(model, speed)
    if model.speed_parameter and model.speed_parameter not in overrides:
        overrides[model.speed_parameter] = float(speed)
        model = build_model(desc, source=source, overrides=overrides)
    if incline:
        if not np.isfinite(incline) or abs(incline) >= np.pi / 2:
            raise ModelError(f"incline {incline} rad: expected a gradient between -pi/2 and pi/2")
        model.incline = float(incline)
        model.ignorable[model.planar_cols[3]] = False
    return model


def check_speed(model, speed):
    if not np.isfinite(speed):
        raise ModelError(f"speed must be finite, got {speed}")
    # The listings' linear tyres divide by the contact speed; the compliant
    # tyres regularise low speed (compliant_contact.regularised_speed).
    if any(getattr(t, "needs_motion", True) for t in model.tyres) and speed <= 0:
        raise ModelError(f"{model.name}: speed {speed:g} m/s: the tyre relaxation model needs forward motion (speed > 0)")
    if speed < 0:
        raise ModelError(f"{model.name}: speed {speed:g} m/s: expected a speed >= 0")


def straight_running_state(model, speed):
    """State of upright straight running at ``speed`` with wheels rolling.

    Exact for machines without suspension compliance (the Sharp models, the
    benchmark); compliant machines need the trim solver for their sag.
    """
    check_speed(model, speed)
    x = np.zeros(model.n_states)
    n = model.n
    spin_radius = {w.spin: w.radius for w in model.wheels}
    fwd = model.planar_cols[0]
    for j, k in enumerate(model.indep):
        if k == fwd:
            x[n + j] = speed
        elif k in spin_radius:
            x[n + j] = -speed / spin_radius[k]
    return x


def straight_running_states(model, speeds):
    """``straight_running_state`` at every speed, stacked (N, n_states): the
    same entries by the same arithmetic, without a Python loop per speed."""
    speeds = np.asarray(speeds, dtype=float).reshape(-1)
    bad = ~np.isfinite(speeds) | (speeds < 0)
    if any(getattr(t, "needs_motion", True) for t in model.tyres):
        bad |= speeds <= 0
    for v in speeds[bad][:1]:
        check_speed(model, float(v))          # its message
    X = np.zeros((len(speeds), model.n_states))
    n = model.n
    spin_radius = {w.spin: w.radius for w in model.wheels}
    fwd = model.planar_cols[0]
    for j, k in enumerate(model.indep):
        if k == fwd:
            X[:, n + j] = speeds
        elif k in spin_radius:
            X[:, n + j] = -speeds / spin_radius[k]
    return X
