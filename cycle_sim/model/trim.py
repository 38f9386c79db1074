"""Trim: direct Newton solution of steady states (thesis 7.1 uses closed-loop
simulation to reach them; a direct solve is faster and far more accurate).

A steady state of straight running or steady cornering keeps every
non-ignorable coordinate, every independent speed and every tyre state
constant, while x, y, yaw and the wheel angles advance at constant rates.
Unknowns: those coordinates, speeds and tyre states, plus the free inputs
(steer torque, and the drive torque where the forward speed is a state);
prescribed: the forward speed and the roll angle.  The Jacobian is exact
(complex step), so Newton converges quadratically; large roll angles are
reached by continuation from upright.

Model layer (no analysis imports): the simulator starts runs from trims;
the analysis imports it from here.
"""
from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from cycle_sim.errors import ConvergenceError, ModelError
from cycle_sim.model.compiled import xdot as fast_xdot
from cycle_sim.model.dynamics import evaluate
from cycle_sim.model.jacobian import complex_step_jacobian
from cycle_sim.model.operating import model_at_speed, straight_running_state

DRIVE_INPUTS = ("rear_wheel_torque", "drive_torque", "rear_torque")


@dataclass
class Trim:
    model: object
    x: np.ndarray
    inputs: np.ndarray
    speed: float
    roll: float
    iterations: int
    residual: float                 # max |steady residual| (SI units of each rate)
    free_inputs: list
    balance: dict = field(default_factory=dict)

    @property
    def states(self):
        return dict(zip(self.model.state_names, map(float, self.x)))

    def input(self, name):
        return float(self.inputs[self.model.inputs.index(name)])

    @property
    def steer_torque(self):
        return self.input("steer_torque") if "steer_torque" in self.model.inputs else 0.0

    @property
    def yaw_rate(self):
        ev = evaluate(self.model, 0.0, self.x, self.inputs)
        return float(ev.u[self.model.planar_cols[3]])

    def as_dict(self):
        return {"machine": self.model.name, "speed": self.speed, "roll_rad": self.roll,
                "yaw_rate": self.yaw_rate, "steer_torque": self.steer_torque,
                "inputs": dict(zip(self.model.inputs, map(float, self.inputs))),
                "states": self.states, "iterations": self.iterations, "residual": self.residual,
                "balance": self.balance}


def _layout(model, free_inputs):
    n = model.n
    nonign = [i for i in range(n) if not model.ignorable[i]]
    speeds = list(range(n, n + len(model.indep)))
    aux = list(range(n + len(model.indep), model.n_states))
    eq_rows = nonign + speeds + aux            # derivatives that must vanish
    unknown_x = nonign + speeds + aux
    free = [model.inputs.index(nm) for nm in free_inputs]
    return eq_rows, unknown_x, free


def _forward_speed_is_state(model):
    fwd = model.planar_cols[0]
    return fwd in list(model.indep)


def default_free_inputs(model):
    free = []
    if "steer_torque" in model.inputs:
        free.append("steer_torque")
    if _forward_speed_is_state(model):
        drive = [nm for nm in DRIVE_INPUTS if nm in model.inputs]
        if not drive:
            raise ModelError(f"{model.name}: the forward speed is free but the machine has no drive-torque input {DRIVE_INPUTS} to hold it")
        free.append(drive[0])
    return free


def split_drive(drive, brake_split):
    """Thesis 5.1.2 with driving torques positive: a drive goes to the rear
    wheel alone, a brake torque is split (1 - lambda) : lambda rear : front."""
    braking = np.real(drive) < 0
    rear = drive * (1.0 - brake_split) if braking else drive
    front = drive * brake_split if braking else 0.0 * drive
    return rear, front


JACOBIANS = ("auto", "batched", "columns")


def solve_steady(model, speed, roll=0.0, x_guess=None, inputs_guess=None, free_inputs=None,
                 tol=1e-9, max_iter=40, acceleration=0.0, brake_split=None, jacobian="auto"):
    """Newton solve of one steady (or quasi-steady accelerating) state.

    ``jacobian``: "columns" differentiates the residual by complex step one
    column per evaluation (numpy or the compiled twin, the reference);
    "batched" takes every column from one call of the compiled complex twin
    (as ``linearise``) and applies the chain rule of the brake split and the
    acceleration targets; "auto" batches when that kernel is available
    (compiled.jacobian_kernel).  The last Jacobian is kept on the result.

    With ``acceleration`` a the forward speed and the wheel spins grow at
    a and (spin / V) a while everything else stays constant: the frozen-time
    operating point of steady acceleration or braking (thesis 7.2).  With
    ``brake_split`` lambda the drive unknown is one torque D split by
    ``split_drive`` into rear_wheel_torque and front_wheel_torque.
    """
    free_inputs = list(free_inputs or default_free_inputs(model))
    split = brake_split is not None
    if split:
        if not ("rear_wheel_torque" in model.inputs and "front_wheel_torque" in model.inputs):
            raise ModelError(f"{model.name}: a brake split needs rear_wheel_torque and front_wheel_torque inputs")
        if not 0.0 <= brake_split <= 1.0:
            raise ModelError(f"brake split lambda {brake_split}: expected 0 <= lambda <= 1")
        free_inputs = [nm for nm in free_inputs if nm not in ("rear_wheel_torque", "front_wheel_torque")] + ["rear_wheel_torque"]
    eq_rows, unknown_x, free = _layout(model, free_inputs)
    if acceleration and not _forward_speed_is_state(model):
        raise ModelError(f"{model.name}: the forward speed is prescribed by a constraint; steady acceleration needs a free machine")
    roll_idx = model.coord_names.index("roll") if "roll" in model.coord_names else None
    fwd_state = model.n + list(model.indep).index(model.planar_cols[0]) if _forward_speed_is_state(model) else None
    prescribed = [(roll_idx, roll)] if roll_idx is not None else []
    if fwd_state is not None:
        prescribed.append((fwd_state, speed))
    fixed = {i for i, _ in prescribed}
    unknown_x = [i for i in unknown_x if i not in fixed]
    if len(unknown_x) + len(free) != len(eq_rows):
        raise ModelError(f"{model.name}: trim is not square ({len(unknown_x) + len(free)} unknowns, {len(eq_rows)} equations); "
                         f"free inputs {free_inputs}")
    x = straight_running_state(model, speed) if x_guess is None else np.array(x_guess, float)
    u = np.zeros(len(model.inputs)) if inputs_guess is None else np.array(inputs_guess, float)
    for i, v in prescribed:
        x[i] = v

    def pack(x, u):
        return np.concatenate([x[unknown_x], u[free]])

    i_rear = model.inputs.index("rear_wheel_torque") if split else None
    i_front = model.inputs.index("front_wheel_torque") if split else None
    if split:
        u[i_rear] = u[i_rear] + u[i_front]       # the unknown is the total torque D
        u[i_front] = 0.0

    def unpack(z, like_x, like_u):
        xx = like_x.astype(np.result_type(z, float)).copy()
        uu = like_u.astype(np.result_type(z, float)).copy()
        xx[unknown_x] = z[:len(unknown_x)]
        uu[free] = z[len(unknown_x):]
        if split:
            uu[i_rear], uu[i_front] = split_drive(uu[i_rear], brake_split)
        return xx, uu

    spin_rows = [n_idx for n_idx in eq_rows if model.n <= n_idx < model.n + len(model.indep)
                 and model.indep[n_idx - model.n] in {w.spin for w in model.wheels}]

    def residual(z):
        xx, uu = unpack(z, x, u)
        r = fast_xdot(model, 0.0, xx, uu)[eq_rows]      # compiled kernel when built (compiled.py), else numpy
        if acceleration:
            target = np.zeros(len(eq_rows), dtype=r.dtype)
            if fwd_state is not None:
                target[eq_rows.index(fwd_state)] = acceleration
            for row in spin_rows:
                target[eq_rows.index(row)] = xx[row] / speed * acceleration
            r = r - target
        return r

    if jacobian not in JACOBIANS:
        raise ModelError(f"trim jacobian={jacobian!r}: expected one of {', '.join(JACOBIANS)}")
    kern = None
    if jacobian != "columns":
        from cycle_sim.model.compiled import jacobian_kernel
        kern = jacobian_kernel(model, fast=True if jacobian == "batched" else None)
        if kern is None and jacobian == "batched":
            raise ModelError(f"{model.name}: no compiled complex-step kernel for a batched trim Jacobian")

    def batched_jacobian(z):
        """dr/dz from one call of the complex twin: df/dx, df/du at the real point."""
        xx, uu = unpack(np.real(z), x, u)
        A, B = kern.jacobian(0.0, xx, uu)
        cols_u = B[:, free].copy()
        if split:                      # the unknown is the total torque D: chain rule through split_drive
            k = free.index(i_rear)
            h = 1e-30
            d_rear, d_front = split_drive(complex(np.real(z[len(unknown_x) + k]), h), brake_split)
            cols_u[:, k] = B[:, i_rear] * (np.imag(d_rear) / h) + B[:, i_front] * (np.imag(d_front) / h)
        J = np.hstack([A[:, unknown_x], cols_u])[eq_rows]
        if acceleration:               # the spin-rate targets grow with the spins themselves
            for row in spin_rows:
                if row in unknown_x:
                    J[eq_rows.index(row), unknown_x.index(row)] -= acceleration / speed
        return J

    def newton_jacobian(z):
        if kern is not None:
            try:
                return batched_jacobian(z)
            except np.linalg.LinAlgError:
                pass                   # singular at this iterate: numpy names it below
        return complex_step_jacobian(residual, z)

    z = pack(x, u)
    r = np.real(residual(z))
    names = model.state_names
    for it in range(1, max_iter + 1):
        J = newton_jacobian(z)
        try:
            step = np.linalg.lstsq(J, -r, rcond=None)[0]
        except np.linalg.LinAlgError:
            raise ConvergenceError(f"{model.name}: trim Jacobian is singular at iteration {it}") from None
        # damped Newton: halve the step until the residual decreases
        lam, norm0 = 1.0, np.max(np.abs(r))
        while True:
            z_new = z + lam * step
            r_new = np.real(residual(z_new))
            if np.all(np.isfinite(r_new)) and (np.max(np.abs(r_new)) < norm0 or lam < 1e-3):
                break
            lam /= 2
        z, r = z_new, r_new
        if np.max(np.abs(r)) < tol and np.max(np.abs(lam * step)) < 1e-7:
            break
        # at the rounding floor: the Newton step no longer moves z (below 1e-12
        # of it) and the residual is within 100 tol; double precision does no
        # better on rows such as d(Fy)/dt, whose terms are ~1e5 N/s
        if np.max(np.abs(step)) < 1e-12 * max(1.0, np.max(np.abs(z))) and np.max(np.abs(r)) < 100 * tol:
            break
    else:
        worst = np.argsort(-np.abs(r))[:3]
        detail = ", ".join(f"d({names[eq_rows[k]]})/dt = {r[k]:.3g}" for k in worst)
        raise ConvergenceError(f"{model.name}: trim at {speed:g} m/s, roll {roll:g} rad did not converge in {max_iter} iterations; largest residuals: {detail}")
    x, u = unpack(z, x, u)
    result = Trim(model, np.real(x), np.real(u), speed, roll, it, float(np.max(np.abs(r))), free_inputs)
    result.acceleration = acceleration
    result.jacobian = np.real(J)       # d(steady residual)/d(unknowns) at the last Newton step
    return result


def trim(machine, speed, roll=0.0, overrides=None, edits=None, roll_step=0.05, x_guess=None, inputs_guess=None,
         acceleration=0.0, brake_split=None):
    """Steady state of ``machine`` at ``speed`` (m/s) and roll angle (rad).

    Reaches large roll angles by continuation in steps of ``roll_step`` rad.
    ``machine`` may be a name/path or an already built Model.
    """
    model = machine if hasattr(machine, "state_names") else model_at_speed(machine, speed, overrides, edits)
    steps = max(1, int(np.ceil(abs(roll) / roll_step)))
    result = None
    for k in range(1, steps + 1):
        phi = roll * k / steps
        guess_x = x_guess if result is None else result.x
        guess_u = inputs_guess if result is None else result.inputs
        result = solve_steady(model, speed, phi, guess_x, guess_u, acceleration=acceleration, brake_split=brake_split)
    try:
        from cycle_sim.model import balance as balance_mod
        result.balance = balance_mod.balance_errors(model, result.x, result.inputs)
    except (ImportError, AttributeError):
        result.balance = {}
    return result
