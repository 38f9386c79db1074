"""The fast speed sweep (issue 19, item 7) against the reference written out
point by point: model rebuilt and a cold steady state at every speed,
``linearise``, one eigen-decomposition per point, the scalar mode rules
(``classify``, ``_name_lateral_family``), the step-by-step Hungarian tracking
and per-point track naming.  Same eigenvalues to 1e-10, same names, same
track order; and the pieces (vectorised classification, batched tracking,
column Jacobians) equal their one-at-a-time versions."""
import glob
import os

import numpy as np
import pytest

from cycle_analysis import modal
from cycle_analysis.linearisation import linearise
from cycle_analysis.rootlocus import root_locus
from cycle_sim.model.compiled import jacobian_kernel
from cycle_sim.model.equilibrium import operating_state
from cycle_sim.model.operating import model_at_speed, straight_running_state

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))


def reference_locus(machine, speeds):
    eigs, vecs, mode_lists = [], [], []
    for v in speeds:
        model = model_at_speed(machine, float(v))
        x, u = operating_state(model, float(v))
        lin = linearise(model, x, u)
        lam, vec = np.linalg.eig(lin.A)
        names, R = modal._role_matrix(lin.state_names)
        eigs.append(lam)
        vecs.append(vec)
        mode_lists.append(modal._modes_one(lam, vec, np.linalg.inv(vec), names, R, True))
    tracks = modal._track_modes_reference(eigs, vecs)
    track_names = [[None] * len(speeds) for _ in range(tracks.shape[1])]
    for p, ml in enumerate(mode_lists):
        lam = np.array([m.eigenvalue for m in ml])
        targets = tracks[p].real + 1j * np.abs(tracks[p].imag)
        for j, k in enumerate(np.argmin(np.abs(lam[None, :] - targets[:, None]), axis=1)):
            track_names[j][p] = ml[k].name
    return tracks, track_names, mode_lists


def _split_pairs_aligned(fast, ref, names, tol=1e-10):
    """``ref`` and its track names with the two tracks of a complex pair
    exchanged where ``fast`` continues them the other way after they split
    into two real eigenvalues: which real branch continues which conjugate is
    a convention, decided by the last bits of the eigenvalues there."""
    ref, names = ref.copy(), [list(n) for n in names]
    close = lambda a, b: np.abs(a - b) <= tol * (1.0 + np.abs(b))
    for j in range(ref.shape[1]):
        for p in range(ref.shape[0]):
            if close(fast[p, j], ref[p, j]):
                continue
            k = next(k for k in range(ref.shape[1]) if close(fast[p, j], ref[p, k]))
            assert np.any(close(ref[:p, j], np.conj(ref[:p, k]))) and abs(ref[p, j].imag) < tol, (j, k, p)
            ref[p:, [j, k]] = ref[p:, [k, j]]
            for q in range(p, ref.shape[0]):
                names[j][q], names[k][q] = names[k][q], names[j][q]
    return ref, names


@pytest.mark.parametrize("machine, speeds", [("whipple_benchmark", np.linspace(0.0, 10.0, 101)),
                                             ("sl2001", np.linspace(5.0, 60.0, 60))])
def test_fast_speed_sweep_equals_the_point_by_point_reference(machine, speeds):
    locus = root_locus(machine, speeds)
    tracks, track_names, mode_lists = reference_locus(machine, speeds)
    assert locus.tracks.shape == tracks.shape
    tracks, track_names = _split_pairs_aligned(locus.tracks, tracks, track_names)
    assert np.max(np.abs(locus.tracks - tracks) / (1.0 + np.abs(tracks))) < 1e-10
    assert locus.names == track_names
    for got, ref in zip(locus.mode_lists, mode_lists):
        assert [m.name for m in got] == [m.name for m in ref]
        g, r = np.array([m.eigenvalue for m in got]), np.array([m.eigenvalue for m in ref])
        assert np.max(np.abs(g - r) / (1.0 + np.abs(r))) < 1e-10


def _machines():
    return sorted(os.path.basename(p)[:-5] for p in glob.glob(os.path.join(ROOT, "config", "machines", "*.yaml")))


@pytest.mark.parametrize("machine", _machines())
def test_vectorised_mode_rules_equal_the_scalar_rules(machine):
    """Every shipped machine, at speeds where its modes differ (tyre lags,
    wheel hop, suspension pitch, rider lean, twist, weave, wobble...)."""
    mats = []
    for v in (2.0, 5.0, 8.0, 14.0, 20.0, 30.0, 45.0, 60.0):
        model = model_at_speed(machine, v)
        try:
            x, u = operating_state(model, v)
        except Exception:          # a speed the machine has no steady state at
            continue
        lin = linearise(model, x, u)
        mats.append(lin.A)
    assert len(mats) >= 3          # (fewer go by the scalar rules anyway)
    A = np.array(mats)
    lam, vec = np.linalg.eig(A)
    names, R = modal._role_matrix(lin.state_names)
    for sort in (True, False):
        fast = modal.modes_of_matrices(A, lin.state_names, sort=sort)
        for got, l, V in zip(fast, lam, vec):
            ref = modal._modes_one(l, V, np.linalg.inv(V), names, R, sort)
            assert [m.name for m in got] == [m.name for m in ref]
            assert [m.eigenvalue for m in got] == [m.eigenvalue for m in ref]
            for a, b in zip(got, ref):
                assert a.participation == pytest.approx(b.participation, abs=1e-14)


def test_batched_tracking_equals_the_stepwise_hungarian():
    """Crossing, touching and coalescing eigenvalues, handed over in shuffled
    order (the Hungarian decides the near ties; the nearest-eigenvalue steps
    must agree with it everywhere)."""
    rng = np.random.default_rng(7)
    s = np.linspace(0.0, 4.0, 81)
    for trial in range(20):
        n = int(rng.integers(2, 9))
        slopes = rng.normal(size=n) + 1j * rng.normal(size=n)
        base = rng.normal(size=n) + 1j * rng.normal(size=n)
        curv = 0.3 * rng.normal(size=n)
        sets = base[None, :] + slopes[None, :] * s[:, None] + curv[None, :] * s[:, None] ** 2
        if trial % 3 == 0:          # two exactly equal eigenvalues at one point
            sets[40, 1] = sets[40, 0]
        perm = np.array([rng.permutation(n) for _ in s])
        eigs = [row[p] for row, p in zip(sets, perm)]
        Q = [np.linalg.qr(rng.normal(size=(n, n)) + 1j * rng.normal(size=(n, n)))[0] for _ in range(2)]
        vecs = [(Q[0] * (1 - t / 4) + Q[1] * (t / 4))[:, p] for t, p in zip(s, perm)]
        for vl in (None, vecs):
            got = modal.track_modes(eigs, vl)
            ref = modal._track_modes_reference(eigs, vl)
            assert np.array_equal(got, ref)


def test_column_jacobians_equal_the_full_complex_step():
    model = model_at_speed("whipple_benchmark", 5.0)
    kern = jacobian_kernel(model, fast=True)
    X = np.array([straight_running_state(model, v) for v in (0.5, 3.0, 7.0)])
    keep = [i for i in range(model.n_states) if not (i < model.n and model.ignorable[i])]
    assert 0 < len(keep) < model.n_states
    cols = kern.jacobian_columns(0.0, X, keep)
    stacked = kern.jacobians(0.0, X)
    for k, x in enumerate(X):
        A, _ = kern.jacobian(0.0, x)
        assert np.array_equal(stacked[k], A)
        assert np.array_equal(cols[k], A[:, keep])
