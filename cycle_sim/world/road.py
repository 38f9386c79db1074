"""Road profiles: height and slope along the road, and the surface under each wheel.

A :class:`RoadProfile` is a height h(s) (m, positive up) of a road coordinate
s (m) with its slope dh/ds.  :class:`RoadSurface` turns the wheels' contact
points into the road height and unit surface normal under each one (REP-103
axes, as the road node publishes them).  Two road coordinates:

``path`` (default)
    s is the distance each contact point has travelled over the ground
    (horizontal arc length), starting at the contact's x coordinate at the
    first query.  Every wheel then meets the same profile, the rear one
    delayed by the wheelbase: the road forcing of thesis chapter 8
    (g(s) = g_f(s) + exp(-s w_b / v) g_r(s)), also while cornering.
``x``
    s is the world x coordinate: a road laid along x (a bump across the road
    at x = start), which a cornering machine crosses obliquely.

Profile types (``make_profile``; keys in metres and radians):

======== ===================================================================
flat     h = 0
incline  h = (s - start) tan(angle) for s >= start, else 0
sine     h = amplitude sin(2 pi (s - start) / wavelength) for s >= start
         (thesis 8.2.6: "sinusoidal road forcing that begins at t = 1 s")
bump     raised cosine of ``height`` over ``length`` from ``start``
step     ``height`` from ``start`` on; ``length`` > 0 makes it a linear ramp
iso8608  ISO 8608 random road of class A-H: displacement PSD
         G_d(n) = G_d(n0) (n / n0)^-2, n0 = 0.1 cycle/m, G_d(n0) the class's
         geometric mean (A 16e-6 ... H 262144e-6 m^3), realised as a sum of
         ``waves`` cosines at log-spaced spatial frequencies in [n_min, n_max]
         with amplitudes sqrt(2 G_d(n_i) dn_i) and phases drawn from ``seed``
         (numpy default_rng: same seed, same road); faded in over ``fade_in``
csv      heights read from ``file``: two columns distance_m, height_m (a
         header line and '#' comments allowed), linear interpolation, the end
         values held outside the table
======== ===================================================================

The SL2001 model takes only the road height under each tyre (its contact
plane is horizontal at that height, machine file decision 10), so a slope
enters through the heights alone; the normal is reported for other consumers
and for the bag.
"""
from __future__ import annotations

import csv
import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Dict, List, Mapping, Optional, Tuple

import numpy as np

from cycle_sim.errors import ConfigError
from cycle_sim.files.checks import check_keys, number

ROAD_TYPES = ("flat", "incline", "sine", "bump", "step", "iso8608", "csv")
COORDINATES = ("path", "x")
#: ISO 8608 (2016) table: geometric mean of G_d(n0) per class, m^3 (n0 = 0.1 cycle/m).
ISO8608_GD0 = {c: 16e-6 * 4.0 ** k for k, c in enumerate("ABCDEFGH")}
ISO8608_N0 = 0.1

#: Every key a road description may have, with its default (the road node's parameters).
ROAD_DEFAULTS: Dict[str, Any] = {
    "type": "flat",
    "coordinate": "path",
    "start": 0.0,          # m, where the feature begins
    "amplitude": 0.0,      # m, sine peak
    "wavelength": 1.0,     # m, sine
    "height": 0.0,         # m, bump / step
    "length": 0.0,         # m, bump length / step ramp length
    "angle": 0.0,          # rad, incline
    "iso_class": "C",      # iso8608
    "seed": 0,             # iso8608
    "n_min": 0.011,        # cycle/m, iso8608 band (ISO 8608 range 0.011-2.83)
    "n_max": 2.83,
    "waves": 400,
    "fade_in": 5.0,        # m
    "file": "",            # csv
}
_REQUIRED = {"sine": ("amplitude", "wavelength"), "bump": ("height", "length"), "step": ("height",),
             "incline": ("angle",), "iso8608": ("iso_class",), "csv": ("file",)}


class RoadProfile:
    """h(s) and dh/ds, vectorised over s (m)."""

    kind = "flat"

    def height(self, s: np.ndarray) -> np.ndarray:
        return np.zeros_like(np.asarray(s, dtype=float))

    def slope(self, s: np.ndarray) -> np.ndarray:
        return np.zeros_like(np.asarray(s, dtype=float))

    def at(self, s: List[float]) -> Tuple[List[float], List[float]]:
        """(heights, slopes) at a few points given as floats: the per-exchange query
        (two wheels), where numpy's per-call overhead is most of the cost; profiles
        with a closed form override it with scalar math."""
        if type(self) is RoadProfile:           # flat
            return [0.0] * len(s), [0.0] * len(s)
        return (np.asarray(self.height(s), dtype=float).reshape(-1).tolist(),
                np.asarray(self.slope(s), dtype=float).reshape(-1).tolist())


Flat = RoadProfile


@dataclass
class Incline(RoadProfile):
    angle: float
    start: float = 0.0
    kind = "incline"

    def height(self, s):
        s = np.asarray(s, dtype=float)
        return np.where(s >= self.start, (s - self.start) * math.tan(self.angle), 0.0)

    def slope(self, s):
        s = np.asarray(s, dtype=float)
        return np.where(s >= self.start, math.tan(self.angle), 0.0)


@dataclass
class Sine(RoadProfile):
    amplitude: float
    wavelength: float
    start: float = 0.0
    kind = "sine"

    def height(self, s):
        s = np.asarray(s, dtype=float)
        return np.where(s >= self.start,
                        self.amplitude * np.sin(2 * np.pi * (s - self.start) / self.wavelength), 0.0)

    def slope(self, s):
        s = np.asarray(s, dtype=float)
        k = 2 * np.pi / self.wavelength
        return np.where(s >= self.start, self.amplitude * k * np.cos(k * (s - self.start)), 0.0)

    def at(self, s):
        a, s0, lam = self.amplitude, self.start, self.wavelength
        k = 2 * np.pi / lam
        h = [a * math.sin(2 * np.pi * (v - s0) / lam) if v >= s0 else 0.0 for v in s]
        d = [a * k * math.cos(k * (v - s0)) if v >= s0 else 0.0 for v in s]
        return h, d


@dataclass
class Bump(RoadProfile):
    height_m: float
    length: float
    start: float = 0.0
    kind = "bump"

    def _phase(self, s):
        s = np.asarray(s, dtype=float)
        inside = (s >= self.start) & (s <= self.start + self.length)
        return inside, 2 * np.pi * (s - self.start) / self.length

    def height(self, s):
        inside, ph = self._phase(s)
        return np.where(inside, 0.5 * self.height_m * (1 - np.cos(ph)), 0.0)

    def slope(self, s):
        inside, ph = self._phase(s)
        return np.where(inside, 0.5 * self.height_m * np.sin(ph) * 2 * np.pi / self.length, 0.0)


@dataclass
class Step(RoadProfile):
    height_m: float
    start: float = 0.0
    length: float = 0.0       # ramp length; 0 = ideal step
    kind = "step"

    def height(self, s):
        s = np.asarray(s, dtype=float)
        if self.length <= 0:
            return np.where(s >= self.start, self.height_m, 0.0)
        return self.height_m * np.clip((s - self.start) / self.length, 0.0, 1.0)

    def slope(self, s):
        s = np.asarray(s, dtype=float)
        if self.length <= 0:
            return np.zeros_like(s)
        inside = (s >= self.start) & (s <= self.start + self.length)
        return np.where(inside, self.height_m / self.length, 0.0)


@dataclass
class ISO8608(RoadProfile):
    road_class: str
    seed: int = 0
    start: float = 0.0
    n_min: float = 0.011
    n_max: float = 2.83
    waves: int = 400
    fade_in: float = 5.0
    kind = "iso8608"
    frequencies: np.ndarray = field(init=False, repr=False)
    amplitudes: np.ndarray = field(init=False, repr=False)
    phases: np.ndarray = field(init=False, repr=False)

    def __post_init__(self):
        edges = np.geomspace(self.n_min, self.n_max, self.waves + 1)
        n = np.sqrt(edges[:-1] * edges[1:])
        dn = np.diff(edges)
        gd = self.gd0 * (n / ISO8608_N0) ** -2.0
        self.frequencies = n
        self.amplitudes = np.sqrt(2.0 * gd * dn)
        self.phases = np.random.default_rng(self.seed).uniform(0.0, 2 * np.pi, self.waves)

    @property
    def gd0(self) -> float:
        return ISO8608_GD0[self.road_class]

    def variance(self) -> float:
        """Height variance of the realised band (m^2): sum A_i^2 / 2 = int G_d dn."""
        return float(np.sum(self.amplitudes ** 2) / 2.0)

    def _fade(self, u):
        if self.fade_in <= 0:
            return np.ones_like(u), np.zeros_like(u)
        r = np.clip(u / self.fade_in, 0.0, 1.0)
        w = 0.5 * (1 - np.cos(np.pi * r))
        dw = np.where((u > 0) & (u < self.fade_in), 0.5 * np.pi / self.fade_in * np.sin(np.pi * r), 0.0)
        return w, dw

    def height(self, s):
        s = np.atleast_1d(np.asarray(s, dtype=float))
        u = s - self.start
        arg = 2 * np.pi * np.outer(u, self.frequencies) + self.phases
        raw = np.cos(arg) @ self.amplitudes
        w, _ = self._fade(u)
        return np.where(u >= 0, w * raw, 0.0)

    def height_uniform(self, s0: float, ds: float, n: int) -> np.ndarray:
        """``height`` at s0 + k ds, k = 0..n-1, by angle addition in blocks:
        cos(a_q + b_r) = cos a_q cos b_r - sin a_q sin b_r with k = B q + r
        turns waves x n cosines into waves x (n/B + B) and two matrix
        products (a 20 s run at 1 ms: 20 000 samples of 400 waves in ~10 ms
        instead of ~0.3 s; the same values to rounding, tests)."""
        n = int(n)
        if n <= 0:
            return np.zeros(0)
        B = max(1, int(math.ceil(math.sqrt(n))))
        q = np.arange(-(-n // B))
        r = np.arange(B)
        w = 2 * np.pi * self.frequencies
        a = np.outer(q * (B * ds), w) + (w * (s0 - self.start) + self.phases)      # (blocks, waves)
        b = np.outer(r * ds, w)                                                     # (B, waves)
        raw = (np.cos(a) * self.amplitudes) @ np.cos(b).T - (np.sin(a) * self.amplitudes) @ np.sin(b).T
        raw = raw.reshape(-1)[:n]
        u = s0 + np.arange(n) * ds - self.start
        fade, _ = self._fade(u)
        return np.where(u >= 0, fade * raw, 0.0)

    def slope(self, s):
        s = np.atleast_1d(np.asarray(s, dtype=float))
        u = s - self.start
        arg = 2 * np.pi * np.outer(u, self.frequencies) + self.phases
        raw = np.cos(arg) @ self.amplitudes
        draw = -np.sin(arg) @ (2 * np.pi * self.frequencies * self.amplitudes)
        w, dw = self._fade(u)
        return np.where(u >= 0, w * draw + dw * raw, 0.0)


@dataclass
class CsvProfile(RoadProfile):
    path: str
    distance: np.ndarray = field(init=False, repr=False)
    heights: np.ndarray = field(init=False, repr=False)
    kind = "csv"

    def __post_init__(self):
        self.distance, self.heights = read_profile_csv(self.path)

    def height(self, s):
        return np.interp(np.asarray(s, dtype=float), self.distance, self.heights)

    def slope(self, s):
        s = np.asarray(s, dtype=float)
        seg = np.diff(self.heights) / np.diff(self.distance)
        i = np.searchsorted(self.distance, s, side="right") - 1
        inside = (i >= 0) & (i < len(seg))
        return np.where(inside, seg[np.clip(i, 0, len(seg) - 1)], 0.0)


def read_profile_csv(path: str) -> Tuple[np.ndarray, np.ndarray]:
    """Two columns distance_m, height_m; ConfigError naming the file and line."""
    p = Path(path)
    try:
        text = p.read_text(encoding="utf-8")
    except OSError as err:
        raise ConfigError(f"road.file {path!r}: cannot read: {err.strerror}") from None
    except UnicodeDecodeError:
        raise ConfigError(f"road.file {path!r}: not UTF-8 text") from None
    rows = []
    for lineno, row in enumerate(csv.reader(text.splitlines()), start=1):
        if not row or not "".join(row).strip() or row[0].lstrip().startswith("#"):
            continue
        try:
            if len(row) < 2:
                raise ValueError
            d, h = float(row[0]), float(row[1])
        except ValueError:
            if not rows and not all(_is_number(c) for c in row[:2]):
                continue   # a header line before the data
            raise ConfigError(f"road.file {path}: line {lineno}: expected two numbers "
                              f"'distance_m, height_m', got {','.join(row)!r}") from None
        if not (math.isfinite(d) and math.isfinite(h)):
            raise ConfigError(f"road.file {path}: line {lineno}: non-finite value")
        rows.append((d, h))
    if len(rows) < 2:
        raise ConfigError(f"road.file {path}: expected at least two rows 'distance_m, height_m'")
    arr = np.array(rows)
    if np.any(np.diff(arr[:, 0]) <= 0):
        k = int(np.flatnonzero(np.diff(arr[:, 0]) <= 0)[0])
        raise ConfigError(f"road.file {path}: distances must increase strictly "
                          f"(row {k + 2} has {arr[k + 1, 0]:g} after {arr[k, 0]:g})")
    return arr[:, 0].copy(), arr[:, 1].copy()


def _is_number(text: str) -> bool:
    try:
        float(text)
        return True
    except ValueError:
        return False


def _num(spec: Mapping[str, Any], key: str, where: str, minimum: Optional[float] = None,
         positive: bool = False) -> float:
    return number(spec[key], f"{where}.{key}", positive=positive, minimum=minimum)


def road_spec(spec: Optional[Mapping[str, Any]], where: str = "road") -> Dict[str, Any]:
    """The full road description (defaults filled in), validated; ConfigError names the key."""
    check_keys(spec or {}, ROAD_DEFAULTS, where, expected=f"expected some of {sorted(ROAD_DEFAULTS)}")
    spec = dict(spec or {})
    kind = spec.get("type", "flat")
    if kind not in ROAD_TYPES:
        raise ConfigError(f"{where}.type: unknown road type {kind!r}; expected one of {', '.join(ROAD_TYPES)}")
    for key in _REQUIRED.get(kind, ()):
        if key not in spec:
            raise ConfigError(f"{where}: road type {kind!r} needs the key {key!r}")
    full = dict(ROAD_DEFAULTS)
    full.update(spec)
    make_profile(full, where)      # validates every value the type uses
    return full


def make_profile(spec: Mapping[str, Any], where: str = "road") -> RoadProfile:
    """A RoadProfile from a description (missing keys take ROAD_DEFAULTS)."""
    full = dict(ROAD_DEFAULTS)
    full.update(spec or {})
    kind = full["type"]
    if kind not in ROAD_TYPES:
        raise ConfigError(f"{where}.type: unknown road type {kind!r}; expected one of {', '.join(ROAD_TYPES)}")
    if full["coordinate"] not in COORDINATES:
        raise ConfigError(f"{where}.coordinate: expected one of {COORDINATES}, got {full['coordinate']!r}")
    start = _num(full, "start", where)
    if kind == "flat":
        return RoadProfile()
    if kind == "incline":
        angle = _num(full, "angle", where)
        if not abs(angle) < math.pi / 4:
            raise ConfigError(f"{where}.angle: expected |angle| < pi/4 rad, got {angle:g}")
        return Incline(angle, start)
    if kind == "sine":
        return Sine(_num(full, "amplitude", where), _num(full, "wavelength", where, positive=True), start)
    if kind == "bump":
        return Bump(_num(full, "height", where), _num(full, "length", where, positive=True), start)
    if kind == "step":
        return Step(_num(full, "height", where), start, _num(full, "length", where, minimum=0.0))
    if kind == "iso8608":
        cls = str(full["iso_class"]).strip().upper()
        if cls not in ISO8608_GD0:
            raise ConfigError(f"{where}.iso_class: expected one of A-H (ISO 8608), got {full['iso_class']!r}")
        seed = full["seed"]
        if isinstance(seed, bool) or not isinstance(seed, int) or seed < 0:
            raise ConfigError(f"{where}.seed: expected an integer >= 0, got {seed!r}")
        n_min = _num(full, "n_min", where, positive=True)
        n_max = _num(full, "n_max", where, positive=True)
        if not n_max > n_min:
            raise ConfigError(f"{where}.n_max: expected > n_min ({n_min:g} cycle/m), got {n_max:g}")
        waves = full["waves"]
        if isinstance(waves, bool) or not isinstance(waves, int) or not 1 <= waves <= 100000:
            raise ConfigError(f"{where}.waves: expected an integer in 1..100000, got {waves!r}")
        return ISO8608(cls, seed, start, n_min, n_max, waves, _num(full, "fade_in", where, minimum=0.0))
    # csv
    path = str(full["file"])
    if not path:
        raise ConfigError(f"{where}.file: the csv road type needs a file (two columns distance_m, height_m)")
    return CsvProfile(path)


class RoadSurface:
    """Height and normal under each contact point, tracking the path coordinate.

    ``query(points, directions)`` takes the contact points (n, 3) and their
    longitudinal directions (n, 3), REP-103 world axes, and returns the road
    heights (n,) and unit normals (n, 3).  In ``path`` mode each contact's s
    starts at its x and grows by the horizontal distance it moves between
    queries; ``reset()`` (or a query with an earlier time) starts again.
    """

    def __init__(self, profile: RoadProfile, coordinate: str = "path") -> None:
        if coordinate not in COORDINATES:
            raise ConfigError(f"road.coordinate: expected one of {COORDINATES}, got {coordinate!r}")
        self.profile = profile
        self.coordinate = coordinate
        self.reset()

    def reset(self) -> None:
        self._s: Optional[list] = None        # path coordinate of each point so far
        self._last: Optional[list] = None     # and where it was
        self._t_ns: Optional[int] = None

    def coordinates(self, points: np.ndarray, directions: np.ndarray,
                    t_ns: Optional[int] = None) -> Tuple[np.ndarray, np.ndarray]:
        """Road coordinate s (n,) and horizontal unit tangent (n, 2) of each point."""
        s, tangent = self._coordinates(np.asarray(points, dtype=float).reshape(-1, 3).tolist(),
                                       np.asarray(directions, dtype=float).reshape(-1, 3).tolist(), t_ns)
        return np.array(s, dtype=float), np.array(tangent, dtype=float).reshape(-1, 2)

    def _coordinates(self, pts: List[List[float]], dirs: List[Any], t_ns: Optional[int]):
        # scalar math per point: a handful of contacts per exchange, where numpy's
        # per-call overhead would dominate
        if t_ns is not None and self._t_ns is not None and t_ns < self._t_ns:
            self.reset()           # the simulation was reset: time went back
        if self._s is not None and len(self._s) != len(pts):
            self.reset()
        if self.coordinate == "x":
            s = [p[0] for p in pts]
            tangent = [(1.0, 0.0)] * len(pts)
        else:
            tangent = []
            for dx, dy, _ in dirs:
                norm = math.hypot(dx, dy)
                tangent.append((dx / norm, dy / norm) if norm > 1e-12 else (1.0, 0.0))
            if self._s is None:
                s = [p[0] for p in pts]
            else:
                s = [s0 + math.hypot(p[0] - q[0], p[1] - q[1]) for s0, p, q in zip(self._s, pts, self._last)]
            self._s, self._last = s, pts
        if t_ns is not None:
            self._t_ns = t_ns
        return s, tangent

    def query(self, points, directions, t_ns: Optional[int] = None) -> Tuple[np.ndarray, np.ndarray]:
        h, normals = self.query_lists(np.asarray(points, dtype=float).reshape(-1, 3).tolist(),
                                      np.asarray(directions, dtype=float).reshape(-1, 3).tolist(), t_ns)
        return np.array(h, dtype=float), np.array(normals, dtype=float).reshape(-1, 3)

    def query_lists(self, points: List[List[float]], directions: List[Any], t_ns: Optional[int] = None):
        """:meth:`query` on plain lists of floats (points [[x, y, z]], directions [(dx, dy, dz)]):
        (heights [h], normals [(nx, ny, nz)]).  What the road node and the offline loop
        call per exchange, without numpy arrays in or out."""
        s, tangent = self._coordinates(points, directions, t_ns)
        h, dh = self.profile.at(s)
        normals = []
        for d, (tx, ty) in zip(dh, tangent):
            k = 1.0 / math.sqrt(1.0 + d * d)         # |(-dh t, 1)| with |t| = 1
            normals.append((-d * tx * k, -d * ty * k, k))
        return h, normals
