"""The model's linear solves, in one place so that the code generator can
record them.  Numerically (the numpy path) every one is ``np.linalg.solve``.

Traced for the generated C:

- ``solve``: a ``solve`` node, an LU with partial pivoting on the run-time
  values;
- ``solve_spd`` (the mass matrices, symmetric positive definite whatever the
  configuration): an LDL^T factorisation without pivoting written out as
  ordinary graph nodes from A's lower triangle.  Straight-line code over the
  structural non-zeros (constant folding drops the zero terms), no pivot
  search: the SL2001 13 x 13 mass-matrix solve was half of the right-hand
  side's time as an LU loop (perf), and in the ensemble stepper it was done
  lane by lane; as nodes it is vectorised with the rest.  A non-positive
  pivot (a mass matrix that is not positive definite: a broken model) gives a
  non-finite derivative, which every stepper reports.
"""
from __future__ import annotations

import numpy as np

from cycle_sim.model.codegen.tracer import is_traced, solve_node


def solve(A, b):
    if getattr(A, "dtype", None) == object or getattr(b, "dtype", None) == object:
        if is_traced(A, b):
            return solve_node(A, b)
        A, b = np.asarray(A, dtype=float), np.asarray(b, dtype=float)
    return np.linalg.solve(A, b)


def solve_spd(A, b):
    """x = A^-1 b for a symmetric positive definite A (see the module docstring)."""
    if getattr(A, "dtype", None) == object or getattr(b, "dtype", None) == object:
        if is_traced(A, b):
            return _ldlt_solve(np.asarray(A, dtype=object), np.asarray(b, dtype=object))
        A, b = np.asarray(A, dtype=float), np.asarray(b, dtype=float)
    return np.linalg.solve(A, b)


def _is_zero(v):
    return not hasattr(v, "id") and v == 0


def _ldlt_solve(A, b):
    n = len(A)
    L = [[0.0] * n for _ in range(n)]
    d_ = [0.0] * n
    inv_d = [0.0] * n
    for j in range(n):
        # v_k = L_jk d_k, d_j = A_jj - sum_k L_jk v_k
        v = [(k, L[j][k] * d_[k]) for k in range(j) if not _is_zero(L[j][k])]
        d = A[j, j]
        for k, vk in v:
            d = d - L[j][k] * vk
        d_[j] = d
        inv_d[j] = 1.0 / d
        for i in range(j + 1, n):
            s = A[i, j]
            for k, vk in v:
                if not _is_zero(L[i][k]):
                    s = s - L[i][k] * vk
            L[i][j] = 0.0 if _is_zero(s) else s * inv_d[j]
    B = b.reshape(n, -1)
    X = np.empty(B.shape, dtype=object)
    for c in range(B.shape[1]):
        z = [0.0] * n
        for i in range(n):
            s = B[i, c]
            for k in range(i):
                if not _is_zero(L[i][k]) and not _is_zero(z[k]):
                    s = s - L[i][k] * z[k]
            z[i] = s
        x = [0.0] * n
        for i in reversed(range(n)):
            s = z[i] * inv_d[i]
            for k in range(i + 1, n):
                if not _is_zero(L[k][i]) and not _is_zero(x[k]):
                    s = s - L[k][i] * x[k]
            x[i] = s
        X[:, c] = x
    return X[:, 0] if b.ndim == 1 else X
