"""The right-hand side: x = [q, u_independent, tyre states] -> dx/dt.

Constrained equations of motion (Kane/embedding form).  With constraints
A(q) u = b split into dependent speeds u_D (one per constraint, named by its
``eliminates``) and independent u_R,

    u   = T u_R + u_p,          T = [I ; -A_D^-1 A_R]
    udot = T udot_R + s,        s = [0 ; -A_D^-1 c]      (A udot + c = 0)
    (T' M T) udot_R = -T' (h + M s)

where M is the CRBA mass matrix and h = C - Q the RNEA bias forces with every
applied force.  The same function serves simulation and linearisation; it
accepts complex states so that complex-step Jacobians are exact.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from cycle_sim.errors import ModelError, NumericalError
from cycle_sim.model.bias_forces import bias_forces
from cycle_sim.model.contact import wheel_geometry
from cycle_sim.model.kinematics import positions, qdot, velocities
from cycle_sim.model.linalg import solve, solve_spd
from cycle_sim.model.mass_matrix import body_inertias, mass_matrix


@dataclass
class Evaluation:
    xdot: np.ndarray
    u: np.ndarray          # full generalised speeds
    udot: np.ndarray       # full generalised accelerations
    kin: object
    geos: list
    outputs: dict | None


def split_state(model, x):
    n, nr = model.n, len(model.indep)
    return x[:n], x[n:n + nr], x[n + nr:]


def full_speeds(model, kin, geos, uR):
    """All generalised speeds from the independent ones (velocity constraints)."""
    dtype = np.result_type(kin.R, uR, float)
    u = np.zeros(model.n, dtype=dtype)
    u[model.indep] = uR
    if not model.constraints:
        return u, None
    rows, b = zip(*(c.row(model, kin, geos) for c in model.constraints))
    A = np.array(rows)
    b = np.array(b, dtype=dtype)
    A_D = A[:, model.dep]
    A_R = A[:, model.indep]
    try:
        u[model.dep] = solve(A_D, b - A_R @ uR)
    except np.linalg.LinAlgError:
        names = [model.speed_names[k] for k in model.dep]
        raise ModelError(f"{model.name}: the constraints cannot be solved for the eliminated speeds {names} at this state (singular constraint partition)") from None
    return u, (A, A_D, A_R)


def evaluate(model, t, x, inputs=None, want_outputs=False):
    q, uR, z = split_state(model, x)
    if inputs is None:
        inputs = np.zeros(len(model.inputs))
    kin = positions(model, q)
    geos = [wheel_geometry(model, kin, w, rates=False) for w in model.wheels]
    u, amat = full_speeds(model, kin, geos, uR)
    velocities(model, kin, u)
    geos = [wheel_geometry(model, kin, w, rates=True) for w in model.wheels]

    dtype = np.result_type(kin.V, z, inputs, float)
    f_ext = np.zeros((len(model.bodies), 6), dtype=dtype)
    tau = np.zeros(model.n, dtype=dtype)
    zdot = np.zeros(model.n_aux, dtype=dtype)
    out = {} if want_outputs else None
    for elem in model.forces:
        elem.apply(model, kin, q, inputs, geos, f_ext, tau, out)
    for tyre in model.tyres:
        tyre.apply(model, kin, q, z, inputs, geos, f_ext, tau, zdot, out)

    I6 = body_inertias(model, kin)
    M = mass_matrix(model, kin, I6)
    h = bias_forces(model, kin, I6, f_ext) - tau
    if amat is None:
        udot = solve_spd(M, -h)                      # the mass matrix
        udot_R = udot
    else:
        _, A_D, A_R = amat
        c = np.array([con.bias(model, kin, geos) for con in model.constraints], dtype=dtype)
        X = solve(A_D, A_R)
        y = solve(A_D, c)
        nr = len(model.indep)
        T = np.zeros((model.n, nr), dtype=dtype)
        T[model.indep, np.arange(nr)] = 1.0
        T[model.dep] = -X
        s = np.zeros(model.n, dtype=dtype)
        s[model.dep] = -y
        udot_R = solve_spd(T.T @ M @ T, -T.T @ (h + M @ s))     # the reduced mass matrix
        udot = T @ udot_R + s
    xdot = np.concatenate([qdot(model, q, u), udot_R, zdot])
    if want_outputs:
        for k, nm in enumerate(model.speed_names):
            out[nm] = u[k]
    return Evaluation(xdot, u, udot, kin, geos, out)


def rhs(model, t, x, inputs=None):
    """dx/dt; raises NumericalError naming the first non-finite quantity."""
    xdot = evaluate(model, t, x, inputs).xdot
    if not np.all(np.isfinite(xdot)):
        names = model.state_names
        bad = [names[i] for i in np.flatnonzero(~np.isfinite(xdot))]
        raise NumericalError(f"{model.name}: non-finite derivative of {bad[:5]} at t = {t:g} s")
    return xdot


def mechanical_energy(model, x):
    """Kinetic + gravitational potential energy (J) of the bodies.

    KE = u' M u / 2 over the full generalised speeds; PE = -sum m g z_com
    (SAE: z down).  Tyre and spring energies are not included.
    """
    from cycle_sim.model.mass_matrix import body_inertias, mass_matrix

    q, uR, _ = split_state(model, x)
    kin = positions(model, q)
    geos = [wheel_geometry(model, kin, w, rates=False) for w in model.wheels]
    u, _ = full_speeds(model, kin, geos, uR)
    M = mass_matrix(model, kin, body_inertias(model, kin))
    pe = 0.0
    for b in model.bodies:
        if b.mass:
            pe -= b.mass * model.gravity * (kin.t[b.index] + kin.R[b.index] @ b.com)[2]
    return float(0.5 * u @ M @ u + pe)


def reduced_mass_matrix(model, q):
    """T' M T: the mass matrix of the independent speeds at coordinates q."""
    from cycle_sim.model.mass_matrix import body_inertias, mass_matrix

    kin = positions(model, q)
    geos = [wheel_geometry(model, kin, w, rates=False) for w in model.wheels]
    M = mass_matrix(model, kin, body_inertias(model, kin))
    nr = len(model.indep)
    T = np.zeros((model.n, nr))
    T[model.indep, np.arange(nr)] = 1.0
    if model.constraints:
        _, amat = full_speeds(model, kin, geos, np.zeros(nr))
        _, A_D, A_R = amat
        T[model.dep] = -np.linalg.solve(A_D, A_R)
    return T.T @ M @ T


def check_inertia(model, where):
    """ConfigError if some independent freedom carries no inertia (the
    equations of motion would be singular), naming the freedoms."""
    from cycle_sim.errors import ConfigError

    try:
        Mr = reduced_mass_matrix(model, np.zeros(model.n))
    except (np.linalg.LinAlgError, ModelError):
        raise ConfigError(f"{where}: the constraints cannot be solved for their eliminated speeds "
                          f"{[model.speed_names[k] for k in model.dep]} in the nominal configuration") from None
    if not np.all(np.isfinite(Mr)):
        raise ConfigError(f"{where}: the mass matrix is not finite in the nominal configuration (check masses, inertias and points)")
    try:
        w, v = np.linalg.eigh(Mr)
    except np.linalg.LinAlgError:
        raise ConfigError(f"{where}: the mass matrix cannot be decomposed in the nominal configuration (check masses, inertias and points)") from None
    scale = max(float(np.max(np.abs(w))), 1e-12)
    bad = np.flatnonzero(w <= 1e-10 * scale)
    if bad.size:
        names = sorted({model.speed_names[model.indep[i]] for b in bad for i in np.flatnonzero(np.abs(v[:, b]) > 0.3)})
        raise ConfigError(f"{where}: freedom(s) {names} carry no mass or inertia, so the equations of motion are "
                          f"singular: give the bodies they move a mass/inertia, lock the joint, or constrain it")
