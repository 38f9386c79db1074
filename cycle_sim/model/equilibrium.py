"""Straight-running steady state of a free (unconstrained) machine by a
direct Newton solve: the "straight-running start at a given speed with
consistent wheel spins and tyre states" (SL2001, thesis ch. 5 and 8).

The thesis finds its trims by closed-loop simulation (drive and steer
controllers, 5.1.2); here the steady state is solved for directly, and the
simulation route serves as the cross-check (tests/test_balance.py).

Straight running is symmetric, so every out-of-plane quantity (y, yaw,
roll, rider lean, twist, steer and their rates, lateral tyre forces) is zero
and the in-plane unknowns are

- the in-plane coordinates that are not ignorable (SL2001: z, pitch,
  swing-arm angle, fork travel), with their rates zero;
- the spin rates of the wheels (free states: no rolling constraints), which
  settle at the tyre's steady longitudinal slip;
- the tyre states (zero when straight, solved for generality);
- the drive torque (input ``drive_input``) that holds the speed against the
  aerodynamic drag and the slip losses (SL2001 has no other rolling loss).

The forward speed u_fwd is the given speed.  Residuals: the accelerations of
the in-plane speeds (u_fwd included: that is the drive torque's equation)
and the tyre-state rates.  In-plane/out-of-plane is decided from each
joint's nominal axis (a revolute about y or a slide in the x-z plane is
in-plane), so nothing here is specific to one machine.

Jacobians by complex step (the right-hand side is complex-step safe).
"""
from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from cycle_sim.errors import ConvergenceError, ModelError
from cycle_sim.model.compiled import jacobian_kernel, xdot as fast_xdot
from cycle_sim.model.dynamics import evaluate


@dataclass
class SteadyState:
    """A straight-running steady state: state, inputs and drive torque."""
    speed: float
    x: np.ndarray
    inputs: np.ndarray
    drive_torque: float          # value of ``drive_input`` (N m)
    drive_input: str
    iterations: int
    residuals: dict = field(default_factory=dict)    # name -> value at the solution (all state rates)
    state_names: list = field(default_factory=list)

    def state(self, name):
        return float(self.x[self.state_names.index(name)])

    def __iter__(self):
        """``x, torque = straight_running(...)`` unpacks the state and drive torque."""
        return iter((self.x, self.drive_torque))


def _in_plane_columns(model):
    """Coordinate indices whose motion stays in the plane of symmetry (x-z)."""
    cols = set()
    cx, cy, cz, cpsi = model.planar_cols
    cols.add(cx)
    if cz is not None:
        cols.add(cz)
    for b in model.bodies:
        if b.joint == "planar" or not b.cols:
            continue
        a = b.axis
        if b.joint == "revolute" and abs(abs(a[1]) - 1.0) < 1e-12:
            cols.add(b.cols[0])
        elif b.joint == "prismatic" and abs(a[1]) < 1e-12:
            cols.add(b.cols[0])
    return sorted(cols)


def straight_running(model, speed, inputs=None, drive_input="rear_wheel_torque", tol=1e-9, max_iter=40,
                     guess=None):
    """Steady straight running at ``speed`` (m/s) by Newton's method.

    ``inputs`` are the other inputs held (e.g. road heights), the drive input
    is solved for.  ``tol`` bounds the accelerations (m/s^2, rad/s^2) and the
    tyre-state errors (about N or N m: the rates divided by V / 0.1 m).
    ``guess``: a SteadyState or state to start from (e.g. a nearby speed).  Returns
    a :class:`SteadyState`; raises ConvergenceError naming the residuals
    that did not converge, ModelError if the machine has velocity
    constraints (use ``operating.straight_running_state`` for those).
    """
    if not np.isfinite(speed):
        raise ModelError(f"speed must be finite, got {speed}")
    if model.constraints:
        raise ModelError(f"{model.name}: straight_running solves free machines; this one has velocity constraints "
                         f"({[c.name for c in model.constraints]}): use operating.straight_running_state")
    if drive_input not in model.inputs:
        raise ModelError(f"{model.name}: drive input {drive_input!r} is not an input of the machine ({model.inputs})")
    n, n_aux = model.n, model.n_aux
    nr = len(model.indep)
    names = model.state_names
    u0 = np.zeros(len(model.inputs)) if inputs is None else np.array(inputs, dtype=float)
    i_drive = model.inputs.index(drive_input)
    fwd = model.planar_cols[0]
    in_plane = _in_plane_columns(model)
    coord_unknowns = [k for k in in_plane if not model.ignorable[k]]
    spin_unknowns = [k for k in in_plane if model.ignorable[k] and k != fwd]
    speed_pos = {k: j for j, k in enumerate(model.indep)}
    use_aux = abs(speed) > 1e-12     # at rest the lags are frozen (rate 0): tyre states held at zero
    aux_unknowns = list(range(n_aux)) if use_aux else []

    x_base = np.zeros(model.n_states)
    x_base[n + speed_pos[fwd]] = speed
    if guess is not None:
        x_base[:] = np.asarray(guess.x if isinstance(guess, SteadyState) else guess, dtype=float)
        x_base[n + speed_pos[fwd]] = speed
    spin_radius = {w.spin: w.radius for w in model.wheels}
    p0 = []
    for k in coord_unknowns:
        p0.append(x_base[k])
    for k in spin_unknowns:
        p0.append(x_base[n + speed_pos[k]] if guess is not None else -speed / spin_radius.get(k, 1.0))
    for a in aux_unknowns:
        p0.append(x_base[n + nr + a])
    p0.append(guess.drive_torque if isinstance(guess, SteadyState) else 0.0)
    p = np.array(p0, dtype=float)

    res_rows = [n + speed_pos[k] for k in in_plane] + [n + nr + a for a in aux_unknowns]
    res_names = [f"d({names[r]})/dt" for r in res_rows]
    # tyre-state residuals are rates (N/s, N m/s): divided by a nominal lag
    # rate V / (0.1 m) they are errors of a fraction of a newton (metre)
    lag = max(abs(speed), 1.0) / 0.1
    scale = np.array([1.0] * len(in_plane) + [1.0 / lag] * len(aux_unknowns))
    if len(p) != len(res_rows):
        raise ModelError(f"{model.name}: straight running has {len(p)} unknowns but {len(res_rows)} equations; "
                         f"in-plane coordinates {[model.coord_names[k] for k in in_plane]}")

    def assemble(pp):
        x = x_base.astype(np.result_type(pp, float)).copy()
        j = 0
        for k in coord_unknowns:
            x[k] = pp[j]
            j += 1
        for k in spin_unknowns:
            x[n + speed_pos[k]] = pp[j]
            j += 1
        for a in aux_unknowns:
            x[n + nr + a] = pp[j]
            j += 1
        u = u0.astype(np.result_type(pp, float)).copy()
        u[i_drive] = pp[j]
        return x, u

    def residual(pp):
        x, u = assemble(pp)
        xdot = fast_xdot(model, 0.0, x, u)      # compiled kernel when built (compiled.py), else numpy
        return xdot[res_rows] * scale

    unknown_cols = ([k for k in coord_unknowns] + [n + speed_pos[k] for k in spin_unknowns]
                    + [n + nr + a for a in aux_unknowns])
    kern = jacobian_kernel(model)

    def jacobian(pp):
        if kern is not None:
            # the unknowns' columns on the compiled complex-step twin (the same derivatives)
            x, u = assemble(pp)
            J = kern.jacobian_columns(0.0, x, unknown_cols + [model.n_states + i_drive], u)[0][res_rows]
            return J * scale[:, None]
        cols = []
        for k in range(len(pp)):
            pc = pp.astype(complex)
            pc[k] += 1e-30j
            cols.append(np.imag(residual(pc)) / 1e-30)
        return np.array(cols).T

    r = residual(p)
    it = 0
    J, refresh = None, True
    for it in range(1, max_iter + 1):
        if np.max(np.abs(r)) < tol:
            it -= 1
            break
        if refresh or J is None:
            J = jacobian(p)
        # chord steps: the Jacobian is kept while the residual falls fast (a
        # start from a nearby speed needs one Jacobian)
        r_before = np.linalg.norm(r)
        try:
            step = np.linalg.solve(J, -r)
        except np.linalg.LinAlgError:
            # Undetermined unknowns (e.g. wheel spins of a tyre without slip
            # stiffness): minimum-norm step, they keep their guess.
            step = np.linalg.lstsq(J, -r, rcond=None)[0]
        # backtracking on the residual norm
        t, base = 1.0, np.linalg.norm(r)
        while True:
            p_try = p + t * step
            r_try = residual(p_try)
            if np.all(np.isfinite(r_try)) and (np.linalg.norm(r_try) < base or t < 1e-3):
                break
            t *= 0.5
        p, r = p_try, r_try
        refresh = not np.linalg.norm(r) < 0.1 * r_before
    if not np.max(np.abs(r)) < tol:
        bad = [f"{nm} = {v:.3g}" for nm, v in zip(res_names, r) if not abs(v) < tol]
        raise ConvergenceError(f"{model.name}: straight running at {speed:g} m/s did not converge in {max_iter} "
                               f"Newton iterations (tolerance {tol:g}): {', '.join(bad)}")
    x, u = assemble(p)
    xdot = fast_xdot(model, 0.0, x, u)
    ignored = {model.coord_names[k] for k in range(n) if model.ignorable[k]}
    residuals = {f"d({nm})/dt": float(v) for nm, v in zip(names, np.real(xdot).tolist()) if nm not in ignored}
    return SteadyState(float(speed), np.real(x), np.real(u), float(np.real(u[i_drive])), drive_input, it,
                       residuals, list(names))


def static_equilibrium(model, inputs=None, drive_input="rear_wheel_torque", **kw):
    """The machine at rest on its tyres (straight running at zero speed)."""
    return straight_running(model, 0.0, inputs=inputs, drive_input=drive_input, **kw)


def operating_state(model, speed, inputs=None, drive_input="rear_wheel_torque"):
    """Straight-running start (x, inputs) for any machine.

    Machines with velocity constraints (prescribed speed, rolling without
    slip: the Sharp models, the benchmark) have an exact kinematic state
    (``operating.straight_running_state``, inputs zero); free machines
    (SL2001) get the Newton steady state, its drive torque in the inputs.
    """
    from cycle_sim.model.operating import straight_running_state

    if model.constraints:
        u0 = np.zeros(len(model.inputs)) if inputs is None else np.array(inputs, dtype=float)
        return straight_running_state(model, speed), u0
    s = straight_running(model, speed, inputs=inputs, drive_input=drive_input)
    return s.x, s.inputs
