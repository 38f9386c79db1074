"""Linearisation: A, B, C, D with named states, inputs and outputs.

Jacobians by complex-step differentiation (f(x + i h e_k).imag / h, h =
1e-30): no subtractive cancellation, exact to machine precision, because the
whole right-hand side is written for complex arithmetic.  Central differences
are available as the independent check.

The full state [q, u_R, tyre states] is then reduced to the minimal one:
- ignorable coordinates (x, y, yaw, wheel spin angles on a flat road) are
  dropped: nothing depends on them (checked);
- coordinates fixed by holonomic constraints (contact heights: the benchmark's
  z and pitch) are eliminated with the constraint Jacobian,
  dq_D = -Phi_D^-1 Phi_K dq_K.
So the eigenvalues are those of the constrained mechanical system itself.
"""
from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from cycle_sim.errors import ModelError
from cycle_sim.model.contact import wheel_geometry
from cycle_sim.model.dynamics import evaluate
from cycle_sim.model.kinematics import positions

from cycle_sim.model.jacobian import STEP, complex_step_jacobian  # noqa: F401  (re-exported)


def central_difference_jacobian(f, x, rel_step=1e-6):
    x = np.asarray(x, dtype=float)
    cols = []
    for k in range(len(x)):
        h = rel_step * max(1.0, abs(x[k]))
        xp, xm = x.copy(), x.copy()
        xp[k] += h
        xm[k] -= h
        cols.append((np.real(f(xp)) - np.real(f(xm))) / (2 * h))
    return np.array(cols).T


@dataclass
class LinearModel:
    """dx/dt = A x + B u, y = C x + D u about an operating point."""

    A: np.ndarray
    B: np.ndarray
    C: np.ndarray
    D: np.ndarray
    state_names: list
    input_names: list
    output_names: list
    machine: str = ""
    operating_point: dict = field(default_factory=dict)
    # map from the reduced state to the full (non-ignorable) state, for
    # eigenvector interpretation: full = T @ reduced
    T: np.ndarray | None = None
    full_state_names: list | None = None

    def save_npz(self, path):
        np.savez(path, A=self.A, B=self.B, C=self.C, D=self.D,
                 state_names=np.array(self.state_names), input_names=np.array(self.input_names),
                 output_names=np.array(self.output_names), machine=self.machine)

    def save_mat(self, path):
        from scipy.io import savemat
        savemat(path, {"A": self.A, "B": self.B, "C": self.C, "D": self.D,
                       "state_names": np.array(self.state_names, dtype=object),
                       "input_names": np.array(self.input_names, dtype=object),
                       "output_names": np.array(self.output_names, dtype=object)})

    @classmethod
    def load_npz(cls, path):
        """The LinearModel of a ``cycle-analysis linearise --out FILE.npz`` file."""
        with np.load(path, allow_pickle=False) as d:
            names = lambda k: [str(x) for x in d[k]]  # noqa: E731
            return cls(d["A"], d["B"], d["C"], d["D"], names("state_names"), names("input_names"),
                       names("output_names"), str(d["machine"]) if "machine" in d else "")

    def to_control(self):
        """A python-control StateSpace (``control`` is a core dependency) with
        the state, input and output names as its labels (docs/python_control.md)."""
        try:
            import control
        except ImportError:
            raise ModelError("python-control is not installed (pip install control)") from None
        return control.ss(self.A, self.B, self.C, self.D, states=[str(s) for s in self.state_names],
                          inputs=[str(s) for s in self.input_names],
                          outputs=[str(s) for s in self.output_names], name=self.machine or None)


def _output_function(model, names, t):
    """y(x, inputs) for output names: states by name, speeds, or model outputs."""
    state_names = model.state_names

    def f(x, inputs):
        ys = []
        ev = None
        for nm in names:
            if nm in state_names:
                ys.append(x[state_names.index(nm)])
                continue
            if ev is None:
                ev = evaluate(model, t, x, inputs, want_outputs=True)
            if nm in ev.outputs:
                ys.append(ev.outputs[nm])
            else:
                raise ModelError(f"{model.name}: unknown output {nm!r}; expected a state name or one of {sorted(ev.outputs)}")
        return np.array(ys, dtype=np.result_type(x, inputs, float)) if ys else np.zeros(0, dtype=np.result_type(x, inputs, float))

    return f


def holonomic_jacobian(model, q):
    """Phi(q) and its Jacobian for the holonomic constraints."""
    hol = [c for c in model.constraints if getattr(c, "holonomic", False)]
    if not hol:
        return [], np.zeros((0, model.n))

    def phi(qq):
        kin = positions(model, qq)
        geos = [wheel_geometry(model, kin, w, rates=False) for w in model.wheels]
        return np.array([c.position_error(model, kin, geos) for c in hol])

    return hol, complex_step_jacobian(phi, q)


def linearise(model, x0, inputs0=None, t=0.0, outputs=None, reduce=True, method="complex-step"):
    """Linear model of ``model`` about state x0 and inputs inputs0."""
    x0 = np.asarray(x0, dtype=float)
    if inputs0 is None:
        inputs0 = np.zeros(len(model.inputs))
    inputs0 = np.asarray(inputs0, dtype=float)
    outputs = list(outputs or [])
    jac = complex_step_jacobian if method == "complex-step" else central_difference_jacobian
    nx = len(x0)
    kern = None
    if method == "complex-step":
        # the generated C twin of the RHS, every column in one call (same values to rounding)
        from cycle_sim.model.compiled import jacobian_kernel
        kern = jacobian_kernel(model)
    if kern is not None:
        A_full, B_full = kern.jacobian(t, x0, inputs0)
    else:
        f = lambda x: evaluate(model, t, x, inputs0).xdot
        A_full = jac(f, x0)
        B_full = jac(lambda u: evaluate(model, t, x0, u).xdot, inputs0) if len(inputs0) else np.zeros((nx, 0))
    yf = _output_function(model, outputs, t)
    C_full = jac(lambda x: yf(x, inputs0), x0) if outputs else np.zeros((0, nx))
    D_full = jac(lambda u: yf(x0, u), inputs0) if outputs and len(inputs0) else np.zeros((len(outputs), len(inputs0)))
    names = model.state_names
    if not reduce:
        return LinearModel(A_full, B_full, C_full, D_full, list(names), list(model.inputs), outputs, model.name,
                           {"x0": x0, "inputs0": inputs0, "t": t})

    red_map = _reduction(model, x0[:model.n], A_full)
    return _reduced(model, red_map, A_full, B_full, C_full, D_full, outputs, {"x0": x0, "inputs0": inputs0, "t": t})


def _check_ignorable(model, A_full, keep, ign):
    scale = max(1.0, np.max(np.abs(A_full)))
    leak = np.max(np.abs(A_full[np.ix_(keep, ign)])) if keep else 0.0
    if leak > 1e-8 * scale:
        names = model.state_names
        bad = [names[i] for i in ign if np.max(np.abs(A_full[keep, i])) > 1e-8 * scale]
        raise ModelError(f"{model.name}: coordinates {bad} are declared ignorable but the dynamics depend on them")


def _reduction(model, q0, A_full=None):
    """(keep, rows, T, red): the kept states, the reduced ones among them and
    the map reduced -> kept, from the holonomic constraints at q0."""
    nx, n = model.n_states, model.n
    names = model.state_names
    keep = [i for i in range(nx) if not (i < n and model.ignorable[i])]
    ign = [i for i in range(n) if model.ignorable[i]]
    if ign and A_full is not None:
        _check_ignorable(model, A_full, keep, ign)
    hol, Phi = holonomic_jacobian(model, q0)
    dep_coords = [c.eliminates for c in hol]
    red = [i for i in keep if i not in dep_coords]
    # T maps reduced -> kept (full non-ignorable) state
    T = np.zeros((len(keep), len(red)))
    pos_in_keep = {i: j for j, i in enumerate(keep)}
    for j, i in enumerate(red):
        T[pos_in_keep[i], j] = 1.0
    if dep_coords:
        indep_coords = [i for i in range(n) if i not in dep_coords and not model.ignorable[i]]
        Phi_D = Phi[:, dep_coords]
        Phi_K = Phi[:, indep_coords]
        if np.any(np.abs(Phi[:, ign]) > 1e-9):
            raise ModelError(f"{model.name}: holonomic constraints depend on ignorable coordinates")
        try:
            G = -np.linalg.solve(Phi_D, Phi_K)
        except np.linalg.LinAlgError:
            raise ModelError(f"{model.name}: holonomic constraints cannot be solved for {[names[i] for i in dep_coords]}") from None
        for r, d in enumerate(dep_coords):
            for cidx, ic in enumerate(indep_coords):
                T[pos_in_keep[d], red.index(ic)] = G[r, cidx]
    rows = [pos_in_keep[i] for i in red]
    return keep, rows, T, red


_REDUCTIONS = {}     # (model key, configuration bytes) -> _reduction's result


def _cached_reduction(model, mkey, q0):
    """``_reduction(model, q0)``, remembered by the model's content key (the
    compiled kernel's, which covers the whole model) and q0: a sweep repeated
    on a rebuilt model skips the holonomic constraint Jacobian (a numpy
    complex step, ~2.5 ms for the benchmark bicycle)."""
    key = (mkey, np.asarray(q0, dtype=float).tobytes())
    hit = _REDUCTIONS.get(key)
    if hit is None:
        hit = _reduction(model, q0)
        if len(_REDUCTIONS) >= 64:
            _REDUCTIONS.pop(next(iter(_REDUCTIONS)))
        _REDUCTIONS[key] = hit
    keep, rows, T, red = hit
    return list(keep), list(rows), T.copy(), list(red)


def _reduced(model, red_map, A_full, B_full, C_full, D_full, outputs, operating_point):
    keep, rows, T, red = red_map
    names = model.state_names
    Ak = A_full[np.ix_(keep, keep)]
    A = Ak[rows] @ T
    B = B_full[keep][rows]
    C = C_full[:, keep] @ T
    return LinearModel(A, B, C, D_full, [names[i] for i in red], list(model.inputs), outputs, model.name,
                       operating_point, T, [names[i] for i in keep])


def state_matrices(model, states, inputs):
    """The reduced state matrices A of ``linearise(model, x, u)`` at every
    (x, u) of a sweep over one model, stacked (n_points, n, n), with the
    reduced state names and the last point's LinearModel.  The compiled
    kernel is looked up once, only the Jacobian columns the reduction keeps
    are computed, and the constraint reduction once per distinct
    configuration; the matrices equal ``linearise``'s point by point.  The
    check that no kept rate depends on an ignorable coordinate (a model
    error) is made at the sweep's first and last points."""
    from cycle_sim.model.compiled import jacobian_kernel

    states = [np.asarray(x, dtype=float) for x in states]
    inputs = [np.asarray(u, dtype=float) for u in inputs]
    kern = jacobian_kernel(model)
    if kern is None:
        lins = [linearise(model, x, u) for x, u in zip(states, inputs)]
        return np.array([lin.A for lin in lins]), lins[-1].state_names, lins[-1]
    n, nx = model.n, model.n_states
    from cycle_sim.model.compiled import model_key
    mkey = model_key(model)                         # known already: the kernel was looked up by it
    ign = [i for i in range(n) if model.ignorable[i]]
    keep = [i for i in range(nx) if not (i < n and model.ignorable[i])]
    if len(keep) <= 0.8 * nx:
        # only the kept columns (the ignorable coordinates' are for the check below)
        kcols = kern.jacobian_columns(0.0, states, keep, inputs)
    else:
        kcols = kern.jacobians(0.0, states, inputs)[:, :, keep]
    # the last point's LinearModel needs its full Jacobians (B too); they and
    # the first point's check that no kept rate depends on an ignorable coordinate
    A_last, B_last = kern.jacobian(0.0, states[-1], inputs[-1])
    if ign:
        _check_ignorable(model, kern.jacobian(0.0, states[0], inputs[0], wrt_inputs=False)[0], keep, ign)
        _check_ignorable(model, A_last, keep, ign)
    groups = {}
    for k, x in enumerate(states):
        groups.setdefault(x[:n].tobytes(), []).append(k)
    out = None
    for key, idx in groups.items():
        _, rows, T, _ = _cached_reduction(model, mkey, states[idx[0]][:n])
        part = (kcols[idx] if len(idx) < len(states) else kcols)[:, np.asarray(keep)[rows]] @ T
        if out is None:
            out = np.empty((len(states),) + part.shape[1:])
        out[idx] = part
    nu = len(inputs[-1])
    last = _reduced(model, _cached_reduction(model, mkey, states[-1][:n]), A_last, B_last, np.zeros((0, nx)), np.zeros((0, nu)), [],
                    {"x0": states[-1], "inputs0": inputs[-1], "t": 0.0})
    return out, last.state_names, last
