"""Optimal linear preview steering (in the spirit of Sharp 2007, "Motorcycle
steering control by road preview").

Discrete plant (zero-order hold at the rider's period T, on the RiderPlant
at a trim): x(k+1) = Ad x + Bd u + Ed w0(k), with w_i(k) = kappa(s + i V T) -
kappa0 the path's curvature ahead (i = 0..N) as a shift register
w(k+1) = Dsh w(k) + e_N w_new.  Cost sum x'Qx + u'Ru on the path offset, the
heading error, the roll and steer rates.  The augmented Riccati equation
splits: Px is the plain LQR solution (scipy.linalg.solve_discrete_are), and
because Dsh is nilpotent the preview gains follow exactly from

    Kr[:, i] = G^-1 Bd' (Ac')^i Px Ed,   G = R + Bd' Px Bd,  Ac = Ad - Bd Kx,

(the closed loop's response read backwards: they decay at its slowest pole,
so a finite horizon loses nothing once the gains are small; tests check the
recursion against the full augmented DARE).  u = u_trim - Kx dx - Kr w.

Gains are computed on a (speed, roll) grid of trims, lazily (only the
points a run reaches), memoised per schedule, and interpolated bilinearly:
in speed, and in the trim's path curvature between neighbouring roll
points (curvature is what the path prescribes).  Outside the grid the
nearest point is used (never extrapolated).
"""
from __future__ import annotations

import bisect
import hashlib
import math
import os
import time
from dataclasses import dataclass, field

import numpy as np

from cycle_sim.errors import ConvergenceError, ModelError, NumericalError
from cycle_sim.model.trim import solve_steady
from cycle_sim.world.riders.plant import rider_plant

PREVIEW_WEIGHTS = {
    # Bryson-style: 1 / (acceptable value)^2
    "path_offset": 1 / 0.1 ** 2,         # m
    "heading_error": 1 / 0.1 ** 2,       # rad
    "roll_rate": 1 / 1.0 ** 2,           # rad/s
    "steer_rate": 1 / 2.0 ** 2,          # rad/s
    "steer_torque": 1 / 40.0 ** 2,       # N m (the control weight R)
}
ROLL_WEIGHTS = {
    "roll": 1 / 0.02 ** 2,               # rad
    "roll_integral": 1 / 0.02 ** 2,      # rad s
    "roll_rate": 1 / 0.5 ** 2,
    "steer_rate": 1 / 2.0 ** 2,
    "steer_torque": 1 / 20.0 ** 2,
}


def discretise(A, B, T):
    """Zero-order hold: blocks of expm([[A, B], [0, 0]] T)."""
    # scipy.linalg here, not at import: with the gains cached on disk a run designs
    # nothing, and the import is half a second of a command's start-up
    from scipy.linalg import expm

    n, m = B.shape
    M = np.zeros((n + m, n + m))
    M[:n, :n], M[:n, n:] = A, B
    E = expm(M * T)
    return E[:n, :n], E[:n, n:]


def _diag_cost(names, weights, extra=()):
    q = np.zeros(len(names))
    for k, nm in enumerate(names):
        if nm in weights:
            q[k] = weights[nm]
    return np.diag(q)


def lqr(Ad, Bd, Q, R):
    from scipy.linalg import solve_discrete_are

    try:
        P = solve_discrete_are(Ad, Bd, Q, R)
    except (np.linalg.LinAlgError, ValueError) as err:
        raise NumericalError(f"rider design: the discrete Riccati equation has no stabilising solution ({err})") from None
    G = R + Bd.T @ P @ Bd
    K = np.linalg.solve(G, Bd.T @ P @ Ad)
    return P, K, G


def preview_gains(Ad, Bd, Ed, Q, R, N):
    """(Kx, Kr, Px): LQR state gain and the N+1 preview gains on the disturbance w_0..w_N."""
    P, Kx, G = lqr(Ad, Bd, Q, R)
    Ac = Ad - Bd @ Kx
    Kr = np.zeros((Bd.shape[1], N + 1))
    v = P @ Ed
    Ginv_Bt = np.linalg.solve(G, Bd.T)
    for i in range(N + 1):
        Kr[:, i] = Ginv_Bt @ v
        v = Ac.T @ v
    return Kx, Kr, P


class SchedulePoint:
    """Trim and gains at one grid point, packed in one flat vector so that
    interpolation is one numpy operation (the rider runs at 100 Hz)."""
    FIELDS = ("speed", "roll", "curvature", "xi0", "drive_trim")

    def __init__(self, speed, roll, curvature, x_trim, u_trim, xi0, drive_trim, Kx, Kr, plant=None):
        self.plant = plant
        parts = [np.array([speed, roll, curvature, xi0, drive_trim], float), np.asarray(x_trim, float),
                 np.asarray(u_trim, float), np.asarray(Kx, float).ravel()]
        if Kr is not None:
            parts.append(np.asarray(Kr, float).ravel())
        self.vec = np.concatenate(parts)
        nx, nu, nk = len(x_trim), len(u_trim), np.asarray(Kx).shape[1]
        self.layout = (nx, nu, nk, None if Kr is None else np.asarray(Kr).shape[1])
        self.clamped = False

    @classmethod
    def blend(cls, a, b, w):
        out = cls.__new__(cls)
        out.plant, out.layout, out.clamped = None, a.layout, a.clamped or b.clamped
        out.vec = a.vec if w == 0.0 else (b.vec if w == 1.0 else a.vec + w * (b.vec - a.vec))
        return out

    speed = property(lambda self: self.vec[0])
    roll = property(lambda self: self.vec[1])
    curvature = property(lambda self: self.vec[2])
    xi0 = property(lambda self: self.vec[3])
    drive_trim = property(lambda self: self.vec[4])

    @property
    def x_trim(self):
        return self.vec[5:5 + self.layout[0]]

    @property
    def u_trim(self):
        nx, nu = self.layout[:2]
        return self.vec[5 + nx:5 + nx + nu]

    @property
    def Kx(self):
        nx, nu, nk, _ = self.layout
        a = 5 + nx + nu
        return self.vec[a:a + nk].reshape(1, nk)

    @property
    def Kr(self):
        nx, nu, nk, nr = self.layout
        if nr is None:
            return None
        a = 5 + nx + nu + nk
        return self.vec[a:a + nr].reshape(1, nr)


@dataclass
class GainSchedule:
    """Rider gains on a grid of trims of one machine.

    ``model_for(V)`` returns the model at speed V (the same object for
    machines whose speed is a state; rebuilt for the Sharp listings).
    ``kind``: "preview" (path following) or "roll" (roll tracking).
    """
    model_for: object
    period: float = 0.01
    preview_time: float = 1.5
    kind: str = "preview"
    weights: dict = field(default_factory=dict)
    speeds: np.ndarray = field(default_factory=lambda: np.arange(5.0, 60.01, 2.5))
    rolls: np.ndarray = field(default_factory=lambda: np.radians(np.arange(0.0, 55.01, 5.0)))
    speed_kp: float = 200.0
    speed_ki: float = 200.0
    brake_split: float = 0.9
    _points: dict = field(default_factory=dict, repr=False)
    _rows: dict = field(default_factory=dict, repr=False)
    cache_key: str = None        # set (cache_key_for) to keep the grid points on disk
    design_seconds: float = 0.0
    _nested: int = 0

    def __post_init__(self):
        if self.kind not in ("preview", "roll"):
            raise ModelError(f"rider schedule kind {self.kind!r}: expected preview or roll")
        if not self.period > 0 or not self.preview_time >= 0:
            raise ModelError(f"rider period {self.period} s and preview {self.preview_time} s: expected > 0 and >= 0")
        base = PREVIEW_WEIGHTS if self.kind == "preview" else ROLL_WEIGHTS
        unknown = set(self.weights) - set(base)
        if unknown:
            raise ModelError(f"rider weights {sorted(unknown)}: expected some of {sorted(base)}")
        self.weights = {**base, **self.weights}
        self.speeds = np.asarray(self.speeds, float)
        self.rolls = np.asarray(self.rolls, float)
        self.n_preview = int(round(self.preview_time / self.period)) if self.kind == "preview" else 0
        self._speed_list = [float(v) for v in self.speeds]

    # -- one grid point -------------------------------------------------
    def point(self, iv, jr):
        """SchedulePoint at speeds[iv], roll +-rolls[|jr|] (sign of jr), or None if no trim there."""
        key = (iv, jr)
        if key in self._points:
            return self._points[key]
        t0 = time.perf_counter()
        try:
            return self._point(iv, jr, key)
        finally:
            if not self._nested:
                self.design_seconds += time.perf_counter() - t0

    def _point(self, iv, jr, key):
        cached = self._load(key)
        if cached is not False:
            self._points[key] = cached
            return cached
        pt = self._compute(iv, jr, key)
        self._save(key, pt)
        return pt

    # -- the disk cache: one small .npy per grid point, keyed by the machine's content,
    # the model and rider source code and every design parameter
    def _cache_path(self, key):
        if self.cache_key is None:
            return None
        from cycle_sim.model.compiled import cache_dir
        return cache_dir() / "riders" / self.cache_key / f"{key[0]}_{key[1]}.npy"

    def _load(self, key):
        # one flat .npy per point, [ok, layout (4, -1 = None), vec]: a run reads ~30 of them
        # while the rider runs, and np.load of a .npy costs a fifth of an .npz (zip) one
        path = self._cache_path(key)
        if path is None or not path.is_file():
            return False
        try:
            a = np.load(path, allow_pickle=False)
            if a.ndim != 1 or len(a) < 5:
                return False
            if a[0] != 1.0:
                return None
            pt = SchedulePoint.__new__(SchedulePoint)
            pt.vec, pt.layout, pt.plant, pt.clamped = a[5:].copy(), tuple(
                None if v < 0 else int(v) for v in a[1:5]), None, False
            return pt
        except (OSError, KeyError, ValueError):
            return False        # unreadable: computed again (and rewritten)

    def _save(self, key, pt):
        path = self._cache_path(key)
        if path is None:
            return
        try:
            path.parent.mkdir(parents=True, exist_ok=True)
            tmp = path.with_suffix(f".{os.getpid()}.tmp.npy")
            if pt is None:
                a = np.zeros(5)
            else:
                a = np.concatenate([[1.0], [-1.0 if v is None else float(v) for v in pt.layout], pt.vec])
            np.save(tmp, a, allow_pickle=False)
            os.replace(tmp, path)
        except OSError:
            pass                # a read-only cache only costs time

    def _compute(self, iv, jr, key):
        V = float(self.speeds[iv])
        phi = math.copysign(float(self.rolls[abs(jr)]), jr) if jr else 0.0
        model = self.model_for(V)
        self._nested += 1
        try:
            guess = None if jr == 0 else self.point(iv, jr - int(np.sign(jr)))
        finally:
            self._nested -= 1
        if jr != 0 and guess is None:
            self._points[key] = None
            return None
        try:
            tr = None
            if guess is None:
                tr = solve_steady(model, V, 0.0)
            else:   # continuation from the neighbour towards upright, in steps of <= 0.05 rad
                x, u, phi_prev = guess.x_trim, guess.u_trim, guess.roll
                steps = max(1, int(np.ceil(abs(phi - phi_prev) / 0.05)))
                for k in range(1, steps + 1):
                    tr = solve_steady(model, V, phi_prev + (phi - phi_prev) * k / steps, x, u)
                    x, u = tr.x, tr.inputs
            pt = self._design(model, tr)
        except (ConvergenceError, NumericalError, np.linalg.LinAlgError):
            pt = None
        self._points[key] = pt
        return pt

    def _design(self, model, tr):
        plant = rider_plant(model, tr, self.speed_kp, self.speed_ki, self.brake_split)
        T, w = self.period, self.weights
        if self.kind == "preview":
            Ad, Bd = discretise(plant.A, np.column_stack([plant.B, plant.E]), T)
            Bd, Ed = Bd[:, :1], Bd[:, 1]
            Q = _diag_cost(plant.names, w)
            Kx, Kr, _ = preview_gains(Ad, Bd, Ed, Q, np.array([[w["steer_torque"]]]), self.n_preview)
        else:
            A, B, names = roll_plant(plant)
            Ad, Bd = discretise(A, B, T)
            Q = _diag_cost(names, w)
            _, Kx, _ = lqr(Ad, Bd, Q, np.array([[w["steer_torque"]]]))
            Kr = None
        return SchedulePoint(plant.speed, plant.roll, plant.curvature, plant.x_trim, plant.u_trim, plant.xi0,
                             plant.drive_trim, Kx, Kr, plant)

    # -- interpolation ----------------------------------------------------
    def _speed_bracket(self, V):
        s = self._speed_list
        if V <= s[0]:
            return 0, 0, 0.0, V < s[0]
        if V >= s[-1]:
            return len(s) - 1, len(s) - 1, 0.0, V > s[-1]
        i = bisect.bisect_left(s, V) - 1
        return i, i + 1, (V - s[i]) / (s[i + 1] - s[i]), False

    def _along_roll(self, iv, value, by):
        """Interpolate at one grid speed in the trim's curvature (by="curvature") or roll."""
        sign = 1 if value >= 0 else -1
        key = (iv, sign, by)
        row = self._rows.get(key)
        if row is None:
            p0 = self.point(iv, 0)
            if p0 is None:
                raise ModelError(f"rider: no straight-running trim at {self.speeds[iv]:g} m/s")
            row = self._rows[key] = [[p0], [abs(getattr(p0, by))], False]     # points, |values|, exhausted
        pts, vals, done = row
        target = abs(value)
        while vals[-1] < target and not done:
            j = len(pts)
            nxt = self.point(iv, sign * j) if j < len(self.rolls) else None
            if nxt is None or abs(getattr(nxt, by)) <= vals[-1]:
                row[2] = done = True
                break
            pts.append(nxt)
            vals.append(abs(getattr(nxt, by)))
        if target >= vals[-1]:
            if target > vals[-1] and done:
                out = SchedulePoint.blend(pts[-1], pts[-1], 0.0)
                out.clamped = True
                return out
            return pts[-1]
        if target <= vals[0]:
            return pts[0]
        j = bisect.bisect_right(vals, target)
        a, b = vals[j - 1], vals[j]
        return SchedulePoint.blend(pts[j - 1], pts[j], (target - a) / (b - a))

    def at(self, V, value, by="curvature"):
        """Interpolated trim and gains at speed V and path curvature (or roll) ``value``."""
        i0, i1, w, out = self._speed_bracket(V)
        a = self._along_roll(i0, value, by)
        res = a if i1 == i0 else SchedulePoint.blend(a, self._along_roll(i1, value, by), w)
        if out and not res.clamped:
            res = SchedulePoint.blend(res, res, 0.5)
            res.clamped = True
        return res


def cache_key_for(model, schedule):
    """Disk-cache key of a schedule on ``model``: the machine's content and the model
    source (compiled.model_key), the riders' source, and every design parameter."""
    from cycle_sim.model.compiled import model_key

    h = hashlib.sha256()
    h.update(repr(model_key(model)).encode())
    here = os.path.dirname(os.path.abspath(__file__))
    for name in sorted(os.listdir(here)):
        if name.endswith(".py"):
            with open(os.path.join(here, name), "rb") as fh:
                h.update(name.encode() + fh.read())
    sch = schedule
    h.update(repr((sch.period, sch.preview_time, sch.kind, sorted(sch.weights.items()), sch.speeds.tolist(),
                   sch.rolls.tolist(), sch.speed_kp, sch.speed_ki, sch.brake_split)).encode())
    return h.hexdigest()[:32]


def roll_plant(plant):
    """The RiderPlant without the path states, with the roll error's integral: for roll tracking."""
    names = list(plant.names)
    keep = [k for k in range(len(names)) if k not in (plant.i_d, plant.i_xi)]
    A = plant.A[np.ix_(keep, keep)]
    B = plant.B[keep]
    sub = [names[k] for k in keep]
    n = len(sub)
    A2 = np.zeros((n + 1, n + 1))
    A2[:n, :n] = A
    A2[n, sub.index("roll")] = 1.0
    B2 = np.vstack([B, np.zeros((1, B.shape[1]))])
    return A2, B2, sub + ["roll_integral"]


class PreviewRider:
    """Path following with road preview; steer torque from the scheduled gains,
    drive/brake from the speed loop (``ProfileSpeed``)."""

    kind = "preview"

    def __init__(self, schedule, speed, model):
        self.schedule, self.speed, self.model = schedule, speed, model
        self.i_steer = model.inputs.index("steer_torque")
        self.i_rear = model.inputs.index("rear_wheel_torque")
        self.i_front = model.inputs.index("front_wheel_torque") if "front_wheel_torque" in model.inputs else None
        self.i_roll = model.state_names.index("roll")
        self.schedule_on = "roll"
        self.max_steer_torque = 200.0       # N m: what a rider's arms give (controllers.LEAN_DEFAULTS)
        self.last = None

    def command(self, t, x, path, s, d, xi, dt):
        sch = self.schedule
        if getattr(self, "_idx", None) is None:
            self._setup(sch)
        V = float(x[self._i_u])
        # scheduled on the machine's own roll (a slowly varying state), not on the path
        # ahead: the trim is the steady turn the machine is nearest to, and the
        # preview carries how the path's curvature departs from that turn's
        if self.schedule_on == "roll":
            g = sch.at(V, float(x[self.i_roll]), "roll")
        else:
            g = sch.at(V, float(path.curvature_at(s)), "curvature")
        v = g.vec                                   # [scalars, x_trim, u_trim, Kx, Kr] (SchedulePoint)
        nk = self._nk
        dx = self._dx
        np.subtract(x[self._kept], v[self._idx], out=dx[:nk])
        dx[nk] = d
        dx[nk + 1] = math.remainder(xi - v[3], 2 * math.pi)
        dx[nk + 2] = self.speed.integral / self.speed.ki if self.speed.ki else 0.0
        stations = s + V * self._steps
        w = path.curvature_ahead(stations)
        a, b, c = self._kx, self._kr, self._end
        # sum Kr (w - kappa0) = Kr.w - kappa0 sum Kr
        kr = v[b:c]
        steer = float(v[self._ust] - np.dot(v[a:b], dx) - np.dot(kr, w) + v[2] * kr.sum())
        steer = min(self.max_steer_torque, max(-self.max_steer_torque, steer))
        self.last = (stations, g)
        return self._inputs(t, x, V, s, g, steer, dt)

    def _setup(self, sch):
        m = self.model
        self._kept = self._keep(None)
        self._nk = len(self._kept)
        self._dx = np.empty(self._nk + 3)
        self._i_u = m.n + list(m.indep).index(m.planar_cols[0])
        self._steps = sch.period * np.arange(sch.n_preview + 1)
        nx, nu = m.n_states, len(m.inputs)
        self._idx = 5 + self._kept                  # x_trim entries of the kept states
        self._ust = 5 + nx + self.i_steer
        self._kx = 5 + nx + nu
        self._kr = self._kx + self._nk + 3
        self._end = self._kr + sch.n_preview + 1

    def _keep(self, g):
        if getattr(self, "_kept", None) is None:
            m = self.model
            self._kept = np.array([i for i in range(m.n_states) if not (i < m.n and m.ignorable[i])])
        return self._kept

    def _inputs(self, t, x, V, s, g, steer, dt):
        u = g.u_trim.copy()
        u[self.i_steer] = steer
        self.speed.feedforward = g.drive_trim
        self.speed.position = s
        drive = self.speed.update(t, V, dt)
        rear, front = self.speed.split(drive)
        u[self.i_rear] = rear
        if self.i_front is not None:
            u[self.i_front] = front
        return u


def _wrap(a):
    return (a + np.pi) % (2 * np.pi) - np.pi
