"""Eigen-analysis of a LinearModel: eigenvalues, frequency, damping and named
modes from participation factors, plus continuous mode tracking across sweeps.

Naming uses participation factors (how much each state takes part in each
mode, unit-independent), summed into roles (roll, steer, lateral/yaw, twist,
rider, suspensions, pitch, heave, spin, tyre states).  Names therefore follow
the physics, not the sort order of eigenvalues.
"""
from __future__ import annotations

import re
from dataclasses import dataclass, field

import numpy as np

# role of a generalised speed, by name (machine files use these names)
ROLE_PATTERNS = [
    (r"^u_lat$|^yaw_rate$", "lateral"),
    (r"^roll_rate$", "roll"),
    (r"^steer_rate$", "steer"),
    (r"twist", "twist"),
    (r"lean|rider", "rider"),
    (r"fork|front_susp|front_suspension", "front_suspension"),
    (r"swing|rear_susp|rear_suspension", "rear_suspension"),
    (r"^pitch_rate$", "pitch"),
    (r"^u_z$", "heave"),
    (r"front_spin", "front_spin"),
    (r"rear_spin", "rear_spin"),
    (r"spin", "spin"),
    (r"^u_fwd$", "longitudinal"),
    (r"lateral_shift|steer_head_lat", "twist"),
]
ROLES = ["lateral", "roll", "steer", "twist", "rider", "front_suspension", "rear_suspension",
         "pitch", "heave", "spin", "longitudinal", "other"]


def speed_role(name):
    for pattern, role in ROLE_PATTERNS:
        if re.search(pattern, name):
            return role
    return "other"


@dataclass
class Mode:
    eigenvalue: complex
    name: str
    vector: np.ndarray | None = None
    participation: dict = field(default_factory=dict)

    @property
    def re(self):
        return float(np.real(self.eigenvalue))

    @property
    def im(self):
        return float(np.imag(self.eigenvalue))

    @property
    def frequency_rad_s(self):
        return abs(self.im)

    @property
    def frequency_hz(self):
        return abs(self.im) / (2 * np.pi)

    @property
    def damping_ratio(self):
        mag = abs(self.eigenvalue)
        return float(-self.re / mag) if mag > 0 else 0.0

    def as_dict(self):
        return {"name": self.name, "re": self.re, "im": self.im,
                "frequency_rad_s": self.frequency_rad_s, "frequency_hz": self.frequency_hz,
                "damping_ratio": self.damping_ratio,
                "participation": {k: round(v, 4) for k, v in self.participation.items() if abs(v) >= 1e-4}}


def state_role(name):
    """Role of a reduced state (coordinate, speed or tyre state) by name."""
    if name.endswith(("_Fy", "_Mz", "_Fx", "_beta")):     # _beta: lagged side slip (thesis 9.3.10)
        return "tyre_" + name.split("_")[0]
    if name == "z":
        return "heave"
    role = speed_role(name)
    return speed_role(name + "_rate") if role == "other" else role


def _role_matrix(state_names):
    """(roles, R): R[r, i] = 1 where state i has role r, for summing participation into roles."""
    roles = [state_role(nm) for nm in state_names]
    names = list(dict.fromkeys(roles))
    R = np.zeros((len(names), len(roles)))
    for i, role in enumerate(roles):
        R[names.index(role), i] = 1.0
    return names, R


def participation(lin, vecs, left):
    """Participation factors |v_ki w_ik| per role for every mode (columns).

    Unit-independent (Perez-Arriaga 1982): each mode's factors sum to one, so
    tyre-force states in newtons and angles in radians compare fairly.
    """
    names, R = _role_matrix(lin.state_names)
    return _participation(names, R, vecs, left)


def _participation(names, R, vecs, left):
    p = np.abs(vecs * left.T)
    shares = R @ (p / p.sum(axis=0, keepdims=True))
    return [dict(zip(names, col)) for col in shares.T.tolist()]


def classify(lam, part):
    """Name of one mode from its eigenvalue and participation shares alone.

    Oscillatory modes of the lateral/steer family come back as "lateral-steer"
    and are told apart as a set by ``_name_lateral_family`` (weave, wobble).
    """
    p = lambda *roles: sum(part.get(r, 0.0) for r in roles)
    tyre = {r: v for r, v in part.items() if r.startswith("tyre_")}
    oscillatory = abs(np.imag(lam)) > 1e-9
    freq = abs(np.imag(lam))
    if tyre and sum(tyre.values()) > (0.7 if oscillatory else 0.5):
        return f"{max(tyre, key=tyre.get)[5:]} tyre lag"
    if p("spin", "front_spin", "rear_spin", "longitudinal") > 0.5:
        if p("longitudinal") >= max(p("front_spin"), p("rear_spin")) or p("spin") > 0.5:
            return "forward speed"
        return "front wheel slip" if p("front_spin") > p("rear_spin") else "rear wheel slip"
    if not oscillatory:
        roles = ("roll", "steer", "lateral", "rider", "twist", "front_suspension", "rear_suspension", "pitch", "heave")
        dominant = max(roles, key=lambda r: part.get(r, 0.0))
        if dominant in ("roll", "lateral"):
            return "capsize"
        if dominant == "steer":
            return "castering" if np.real(lam) < 0 else "steer capsize"
        return f"{dominant.replace('_', ' ')} (real)"
    if p("front_suspension", "rear_suspension", "pitch", "heave") > 0.5:
        if p("front_suspension") > 0.4 and freq > 30:
            return "front wheel hop"
        if p("rear_suspension") > 0.4 and freq > 30:
            return "rear wheel hop"
        return "front suspension pitch" if p("front_suspension") >= p("rear_suspension") else "rear suspension pitch"
    if p("rider") > 0.4:
        return "rider lean"
    if p("twist") > 0.5:
        return "frame twist"
    return "lateral-steer"


def _name_lateral_family(mode_list):
    """Weave: the slowest lateral-steer oscillation with real roll and yaw
    content; wobble: of the rest, the one where steer participates most.
    Others: yaw-sideslip (tyre-compliance yaw/side-slip oscillation) or numbered."""
    fam = [m for m in mode_list if m.name == "lateral-steer"]
    p = lambda m, *roles: sum(m.participation.get(r, 0.0) for r in roles)
    weave_c = [m for m in fam if p(m, "roll") >= 0.1 and p(m, "roll", "lateral") >= 0.35]
    weave = min(weave_c, key=lambda m: m.frequency_rad_s) if weave_c else None
    if weave is not None:
        weave.name = "weave"
    rest = [m for m in fam if m is not weave]
    # overdamped steer/tyre-lag pairs (zeta > 0.9) are not the wobble
    wob_c = [m for m in rest if p(m, "steer", "twist", "tyre_front") >= 0.3
             and p(m, "steer", "twist") >= p(m, "lateral") - 0.3 and m.damping_ratio < 0.9]
    wobble = max(wob_c, key=lambda m: p(m, "steer")) if wob_c else None
    if wobble is not None:
        wobble.name = "wobble"
    for m in rest:
        if m is wobble:
            continue
        if p(m, "lateral") >= p(m, "steer"):
            m.name = "yaw-sideslip"
        elif p(m, "twist") > p(m, "steer"):
            m.name = "frame twist"
        elif m.damping_ratio > 0.9:
            m.name = "steer (overdamped)"
        else:
            m.name = "steer oscillation"


def modes(lin, sort=True):
    """All modes of a LinearModel (one entry per conjugate pair, im >= 0)."""
    return modes_of_matrices([lin.A], lin.state_names, sort)[0]


def modes_of_matrices(matrices, state_names, sort=True, eig=None):
    """``modes`` of several state matrices with the same states (a sweep):
    one batched eigen-decomposition, participation and classification
    computed for the whole stack at once; ``eig`` = (eigenvalues, vectors) of
    the stack when already computed."""
    A = np.asarray(matrices)
    lam_all, vec_all = eig if eig is not None else np.linalg.eig(A)
    lam_all, vec_all = np.asarray(lam_all), np.asarray(vec_all)
    try:
        left_all = np.linalg.inv(vec_all)
    except np.linalg.LinAlgError:
        left_all = np.array([_left(v) for v in vec_all])
    names, R = _role_matrix(state_names)
    if len(lam_all) < 3:         # one or two matrices: the scalar rules cost less than the array set-up
        return [_modes_one(lam, vecs, left, names, R, sort) for lam, vecs, left in zip(lam_all, vec_all, left_all)]
    p = np.abs(vec_all * np.swapaxes(left_all, 1, 2))
    shares = R @ (p / p.sum(axis=1, keepdims=True))          # (points, roles, modes)
    labels = _classify_all(lam_all, names, shares)
    if labels is None:                                       # NaN shares: the scalar rules decide
        return [_modes_one(lam, vecs, left, names, R, sort) for lam, vecs, left in zip(lam_all, vec_all, left_all)]
    im, re = lam_all.imag, lam_all.real
    kept = ~(im < -1e-12)                                    # one entry per conjugate pair
    if sort:
        big = np.where(kept, 0.0, np.inf)                    # dropped entries sort last
        order = np.lexsort((re + big, np.abs(im) + big), axis=-1)
    else:
        order = np.argsort(~kept, axis=-1, kind="stable")
    counts = kept.sum(axis=1)
    labels = np.take_along_axis(labels, order, axis=1)       # in the modes' order from here
    if sort:
        valid = np.arange(lam_all.shape[1]) < counts[:, None]
        _name_lateral_all(labels, np.take_along_axis(lam_all, order, axis=1), names,
                          np.take_along_axis(shares, order[:, None, :], axis=2), valid)
    part_rows = np.swapaxes(shares, 1, 2).tolist()
    lam_list, labels = lam_all.tolist(), labels.tolist()
    order, counts = order.tolist(), counts.tolist()
    out_all = []
    for i in range(len(lam_all)):
        rows, lam_i, vecs = part_rows[i], lam_list[i], vec_all[i]
        out = [Mode(complex(lam_i[k]), nm, vecs[:, k], dict(zip(names, rows[k])))
               for k, nm in zip(order[i][:counts[i]], labels[i])]
        if not sort:
            _name_lateral_family(out)
        labs = [m.name for m in out]
        if len(set(labs)) < len(labs):        # (it leaves a list of distinct names as it is)
            _disambiguate(out)
        out_all.append(out)
    return out_all


def _modes_one(lam, vecs, left, names, R, sort):
    """The modes of one matrix by the scalar rules (``classify``)."""
    parts = _participation(names, R, vecs, left)
    out = [Mode(complex(lam[k]), classify(lam[k], parts[k]), vecs[:, k], parts[k])
           for k in range(len(lam)) if not np.imag(lam[k]) < -1e-12]
    if sort:
        out.sort(key=lambda m: (m.frequency_rad_s, m.re))
    _name_lateral_family(out)
    _disambiguate(out)
    return out


_REAL_ROLES = ("roll", "steer", "lateral", "rider", "twist", "front_suspension", "rear_suspension", "pitch", "heave")


def _role_sums(names, shares, zero):
    """(role -> (points, modes) shares, p(*roles): their sum, added role by
    role left to right as the scalar rules add them)."""
    S = {r: shares[:, j, :] for j, r in enumerate(names)}

    def p(*roles):
        acc = zero
        for r in roles:
            acc = acc + S.get(r, zero)
        return acc
    return S, p


def _classify_all(lam, names, shares):
    """``classify`` of every mode of a stack at once: (points, modes) names,
    the same rules in the same order and the same sums (role by role, left to
    right, as ``classify`` adds them), so every comparison is the scalar one.
    None when a share is NaN (left to the scalar rules)."""
    if np.isnan(shares).any():
        return None
    zero = np.zeros(lam.shape)
    S, p = _role_sums(names, shares, zero)

    freq = np.abs(lam.imag)
    osc = freq > 1e-9
    out = np.full(lam.shape, "lateral-steer", dtype=object)
    left = np.ones(lam.shape, dtype=bool)

    def assign(mask, value):
        m = left & mask
        if m.any():
            out[m] = value if not isinstance(value, np.ndarray) else value[m]
            left[m] = False

    tyre = [r for r in names if r.startswith("tyre_")]
    if tyre:
        total = p(*tyre)
        which = np.array([f"{r[5:]} tyre lag" for r in tyre], dtype=object)[
            np.argmax(np.stack([S[r] for r in tyre]), axis=0)]
        assign(total > np.where(osc, 0.7, 0.5), which)
    if left.any():
        spin_fwd = (p("longitudinal") >= np.maximum(p("front_spin"), p("rear_spin"))) | (p("spin") > 0.5)
        slip = np.where(p("front_spin") > p("rear_spin"), "front wheel slip", "rear wheel slip").astype(object)
        assign(p("spin", "front_spin", "rear_spin", "longitudinal") > 0.5, np.where(spin_fwd, "forward speed", slip))
    if left.any():
        dom = np.argmax(np.stack([S.get(r, zero) for r in _REAL_ROLES]), axis=0)
        real_names = np.array(["capsize", "steer", "capsize"] + [f"{r.replace('_', ' ')} (real)" for r in _REAL_ROLES[3:]],
                              dtype=object)[dom]
        real_names = np.where(real_names == "steer", np.where(lam.real < 0, "castering", "steer capsize"), real_names)
        assign(~osc, real_names.astype(object))
    if left.any():
        fs, rs = p("front_suspension"), p("rear_suspension")
        susp = np.where(fs >= rs, "front suspension pitch", "rear suspension pitch").astype(object)
        susp = np.where((rs > 0.4) & (freq > 30), "rear wheel hop", susp)
        susp = np.where((fs > 0.4) & (freq > 30), "front wheel hop", susp)
        assign(p("front_suspension", "rear_suspension", "pitch", "heave") > 0.5, susp.astype(object))
        assign(p("rider") > 0.4, "rider lean")
        assign(p("twist") > 0.5, "frame twist")
    return out


def _name_lateral_all(L, lam, names, shares, valid):
    """``_name_lateral_family`` of every point of a sorted stack at once, in
    place on the (points, modes) names L: modes sorted by frequency, the
    weave (the slowest candidate) is each row's first candidate, the wobble
    its first candidate of largest steer share, as ``min``/``max`` pick."""
    fam = valid & (L == "lateral-steer")
    if not fam.any():
        return
    zero = np.zeros(lam.shape)
    S, p = _role_sums(names, shares, zero)

    mag = np.abs(lam)
    damping = np.where(mag > 0, -lam.real / np.where(mag > 0, mag, 1.0), 0.0)
    rows = np.arange(len(L))

    def first(mask, key=None):
        """Per row, a mask of the first True of ``mask`` (of largest ``key``)."""
        k = np.argmax(mask if key is None else np.where(mask, key, -np.inf), axis=1)
        hit = np.zeros(mask.shape, dtype=bool)
        hit[rows, k] = mask[rows, k]
        return hit

    weave = first(fam & (p("roll") >= 0.1) & (p("roll", "lateral") >= 0.35))
    rest = fam & ~weave
    wobble = first(rest & (p("steer", "twist", "tyre_front") >= 0.3) & (p("steer", "twist") >= p("lateral") - 0.3)
                   & (damping < 0.9), p("steer"))
    other = np.where(p("lateral") >= p("steer"), "yaw-sideslip",
                     np.where(p("twist") > p("steer"), "frame twist",
                              np.where(damping > 0.9, "steer (overdamped)", "steer oscillation"))).astype(object)
    others = rest & ~wobble
    L[others] = other[others]
    L[weave] = "weave"
    L[wobble] = "wobble"


def _left(vecs):
    try:
        return np.linalg.inv(vecs)
    except np.linalg.LinAlgError:
        return np.linalg.pinv(vecs)


def _disambiguate(mode_list):
    """Several modes with one name: numbered by frequency (the first keeps it)."""
    by_name = {}
    for m in mode_list:
        by_name.setdefault(m.name, []).append(m)
    for name, group in by_name.items():
        if len(group) < 2:
            continue
        group.sort(key=lambda m: (m.frequency_rad_s, abs(m.eigenvalue)))
        for i, m in enumerate(group[1:], start=2):
            m.name = f"{name} {i}"


def eigenvalues(lin):
    return np.linalg.eigvals(lin.A)


# ---------------------------------------------------------------------------
# tracking


@dataclass
class Track:
    index: int
    eigenvalues: list
    names: list

    @property
    def name(self):
        counts = {}
        for nm in self.names:
            counts[nm] = counts.get(nm, 0) + 1
        return max(counts, key=counts.get)


def track_modes(eig_lists, vec_lists=None):
    """Continuous tracks through successive full eigenvalue sets.

    Each step is an assignment problem (Hungarian) on the distance between
    eigenvalues, scaled by their size, plus eigenvector dissimilarity (1 - MAC)
    when vectors are given, so modes are followed, not re-sorted per point.
    Returns an (n_points, n) array: column j is track j.

    The result is ``_track_modes_reference``'s (the step-by-step Hungarian):
    the steps are costed all at once along a guessed continuation, and a step
    whose every track has a distinct nearest eigenvalue, nearer than the next
    by a margin, has that as its unique optimal assignment; the Hungarian runs
    only at the other steps.
    """
    npts = len(eig_lists)
    n = len(eig_lists[0])
    for p in range(1, npts):
        if len(eig_lists[p]) != n:
            raise ValueError("eigenvalue sets of different sizes cannot be tracked")
    E = np.asarray(eig_lists, dtype=complex).reshape(npts, n)
    V = None if vec_lists is None else np.asarray(vec_lists, dtype=complex).reshape(npts, n, n)
    idx = np.empty((npts, n), dtype=np.intp)          # raw index of each track at each point
    idx[0] = np.lexsort((np.real(E[0]), np.imag(E[0])))
    if npts > 1:
        G = norm = None
        if V is not None:
            Vh = np.ascontiguousarray(np.conj(np.swapaxes(V[:-1], 1, 2)))     # contiguous: BLAS
            G = np.abs(Vh @ V[1:]) ** 2              # G[p-1][a, b]: raw a at p-1 against raw b at p
            norm = np.sum(np.abs(V) ** 2, axis=1)                            # (npts, n)
        rows = np.arange(n)
        p0 = 1
        window = max(16, 20000 // (n * n))   # small matrices: all steps at once; large ones in windows,
        while p0 < npts:                     # so a wrong guess re-costs at most the rest of one
            end = min(npts, p0 + window)
            _guess_chain(E, G, norm, idx, p0, end)
            P = np.arange(p0, end)
            cost = _batch_cost(E, G, norm, idx, P)
            am = np.argmin(cost, axis=2)
            unique = (np.sort(am, axis=1) == rows).all(axis=1)
            if n > 1:
                two = np.partition(cost, 1, axis=2)
                unique &= ((two[:, :, 1] - two[:, :, 0]) > 1e-9).all(axis=1)
            ok = unique & (am == idx[P]).all(axis=1)
            p0 = end
            for f in np.flatnonzero(~ok).tolist():
                # steps before f are the reference's, so step f's cost is too
                p = P[f]
                new = am[f] if unique[f] else _hungarian_step(E, V, idx, p)
                if not (new == idx[p]).all():
                    idx[p] = new            # the guess was wrong: the later costs are re-made
                    p0 = p + 1
                    break
    return np.take_along_axis(E, idx, axis=1)


def _guess_chain(E, G, norm, idx, p0, end):
    """idx[p0:end] continued from idx[p0 - 1]: each track to the raw
    eigenvalue nearest its last one (a guess; the batch cost then checks it)."""
    cur = E[p0:end]
    prev = E[p0 - 1:end - 1]
    scale = 1.0 + np.abs(prev)[:, :, None]
    c = np.abs(prev[:, :, None] - cur[:, None, :]) / scale
    if G is not None:
        den = norm[p0 - 1:end - 1, :, None] * norm[p0:end, None, :]
        c = c + 0.3 * (1.0 - G[p0 - 1:end - 1] / np.where(den > 0, den, 1.0))
    step = np.argmin(c, axis=2)           # raw at p-1 -> raw at p
    for k, p in enumerate(range(p0, end)):
        idx[p] = step[k][idx[p - 1]]


def _batch_cost(E, G, norm, idx, P):
    """The reference step costs at the steps P, along the tracks idx."""
    prev = np.take_along_axis(E[P - 1], idx[P - 1], axis=1)
    prev2 = np.take_along_axis(E[np.maximum(P - 2, 0)], idx[np.maximum(P - 2, 0)], axis=1)
    pred = np.where((P >= 2)[:, None], 2 * prev - prev2, prev)
    cur = E[P]
    scale = 1.0 + np.abs(prev)[:, :, None]
    cost = np.abs(pred[:, :, None] - cur[:, None, :]) / scale
    cost = np.minimum(cost, np.abs(prev[:, :, None] - cur[:, None, :]) / scale)
    if G is not None:
        num = np.take_along_axis(G[P - 1], idx[P - 1][:, :, None], axis=1)
        den = np.take_along_axis(norm[P - 1], idx[P - 1], axis=1)[:, :, None] * norm[P][:, None, :]
        cost = cost + 0.3 * (1.0 - num / np.where(den > 0, den, 1.0))
    return cost


def _hungarian_step(E, V, idx, p):
    """Step p of the reference: raw indices at p of the tracks."""
    from scipy.optimize import linear_sum_assignment   # here, not at import: scipy.optimize costs ~0.5 s
    prev = E[p - 1][idx[p - 1]]
    pred = 2 * prev - E[p - 2][idx[p - 2]] if p >= 2 else prev
    cost = _step_cost(pred, prev, E[p], None if V is None else V[p - 1][:, idx[p - 1]], None if V is None else V[p])
    rows, cols = linear_sum_assignment(cost)
    out = np.empty(len(rows), dtype=np.intp)
    out[rows] = cols
    return out


def _step_cost(pred, prev, cur, prev_vec, cv):
    scale = 1.0 + np.abs(prev)[:, None]
    cost = np.abs(pred[:, None] - cur[None, :]) / scale
    cost = np.minimum(cost, np.abs(prev[:, None] - cur[None, :]) / scale)
    if prev_vec is not None:
        num = np.abs(prev_vec.conj().T @ cv) ** 2
        den = np.outer(np.sum(np.abs(prev_vec) ** 2, 0), np.sum(np.abs(cv) ** 2, 0))
        mac = num / np.where(den > 0, den, 1.0)
        cost = cost + 0.3 * (1.0 - mac)
    return cost


def _track_modes_reference(eig_lists, vec_lists=None):
    """``track_modes`` step by step, the Hungarian at every step."""
    npts = len(eig_lists)
    n = len(eig_lists[0])
    out = np.zeros((npts, n), dtype=complex)
    from scipy.optimize import linear_sum_assignment
    order = np.lexsort((np.real(eig_lists[0]), np.imag(eig_lists[0])))
    out[0] = np.asarray(eig_lists[0])[order]
    prev_vec = None if vec_lists is None else np.asarray(vec_lists[0])[:, order]
    for p in range(1, npts):
        cur = np.asarray(eig_lists[p])
        if len(cur) != n:
            raise ValueError("eigenvalue sets of different sizes cannot be tracked")
        # predict by linear extrapolation of each track
        pred = 2 * out[p - 1] - out[p - 2] if p >= 2 else out[p - 1]
        cost = _step_cost(pred, out[p - 1], cur, prev_vec, None if vec_lists is None else np.asarray(vec_lists[p]))
        rows, cols = linear_sum_assignment(cost)
        out[p, rows] = cur[cols]
        if vec_lists is not None:
            prev_vec = np.asarray(vec_lists[p])[:, cols]
    return out


def mode_vectors(lin, mode_list=None):
    """Mode shapes: per mode, magnitude and phase (deg) of each coordinate's
    eigenvector component, scaled so the largest coordinate component is 1
    with phase 0.  A coordinate the linear model keeps only as a rate (yaw
    once x, y, yaw are reduced away) is recovered from it as rate / lambda.
    Rates and tyre states are left out: the thesis's mode shapes (fig. 7.10)
    are of angles."""
    mode_list = modes(lin) if mode_list is None else mode_list
    names = list(lin.state_names)
    coords = {}
    for i, n in enumerate(names):
        if n.endswith("_rate"):
            base = n[:-5]
            if base not in names and "spin" not in base:     # wheel spin angles are ignorable
                coords[base] = (i, True)
        elif role_is_coordinate(n, names):
            coords[n] = (i, False)
    out = []
    for m in mode_list:
        if m.vector is None or m.im <= 0:
            continue
        lam = complex(m.eigenvalue)
        comp = {n: (m.vector[i] / lam if from_rate else m.vector[i]) for n, (i, from_rate) in coords.items()}
        big = max(comp.values(), key=abs)
        if abs(big) == 0:
            continue
        comp = {n: v / big for n, v in comp.items()}
        out.append({"mode": m.name, "eigenvalue": [lam.real, lam.imag],
                    "components": {n: {"magnitude": float(abs(v)), "phase_deg": float(np.degrees(np.angle(v)))}
                                   for n, v in comp.items()}})
    return out


def role_is_coordinate(name, names):
    """A state is a coordinate (an angle or displacement) when its rate is a state too."""
    return f"{name}_rate" in names
