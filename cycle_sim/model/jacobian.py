"""Exact Jacobians of the right-hand side by complex-step differentiation,
and what follows from them for the integrator (its stability step limit).

f(x + i h e_k).imag / h with h = 1e-30 has no subtractive cancellation: the
derivative is exact to machine precision because the whole right-hand side
is written for complex arithmetic.
"""
from __future__ import annotations

import numpy as np

STEP = 1e-30
RK4_STABILITY_RADIUS = 2.78     # RK4 is stable for |lambda dt| below ~2.78 on the negative real axis


def complex_step_jacobian(f, x, h=STEP):
    """d f / d x at real x, one column per complex evaluation."""
    x = np.asarray(x, dtype=float)
    cols = []
    for k in range(len(x)):
        xc = x.astype(complex)
        xc[k] += 1j * h
        cols.append(np.imag(f(xc)) / h)
    return np.array(cols).T


def rk4_step_limit(model, x, inputs=None, t=0.0):
    """(largest stable RK4 step in s, fastest eigenvalue) at state x.

    From the eigenvalues of the full Jacobian: RK4's stability region reaches
    about 2.78 along the negative real axis and 2.83 along the imaginary one.
    """
    from cycle_sim.model.compiled import jacobian_kernel
    from cycle_sim.model.dynamics import evaluate

    u = np.zeros(len(model.inputs)) if inputs is None else np.asarray(inputs, float)
    # the compiled complex-step twin where it is built or cached (the same
    # Jacobian to rounding, ~0.2 ms instead of n_states numpy evaluations)
    kern = jacobian_kernel(model)
    if kern is not None:
        J = kern.jacobian(t, np.asarray(x, float), u, wrt_inputs=False)[0]
    else:
        J = complex_step_jacobian(lambda xx: evaluate(model, t, xx, u).xdot, x)
    lam = np.linalg.eigvals(J)
    k = int(np.argmax(np.abs(lam)))
    fastest = lam[k]
    return (RK4_STABILITY_RADIUS / abs(fastest) if abs(fastest) > 0 else np.inf), complex(fastest)
