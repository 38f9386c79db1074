"""Input schedules as data (issue 19): steer pulses, steps, sines,
piecewise-linear tables (from a CSV) and road profiles sampled along the path,
added to a run's held inputs.

A :class:`Schedule` gives the inputs at the RK4 samples t_k = k * dt in one
array (:meth:`Schedule.rows`: one row per sample, held over the step that
starts there, as the step-by-step loop holds them) for the compiled whole-run
stepper (``Run.simulate``), and the same values one sample at a time as a
Python input function (``schedule(t, x)``: the reference path).

Windows (pulse, step, sine start) are taken on step indices, not on floating
times: a pulse from START for LENGTH covers round(START/dt) <= k <
round((START+LENGTH)/dt), so 0.05 s at 1 ms is 50 steps (``START <= k*dt <
START+LENGTH`` counted 51 where rounding put k*dt just below the end).
"""
from __future__ import annotations

import csv
import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import List, Sequence

import numpy as np

from cycle_sim.errors import ConfigError


def _index(seconds: float, dt: float) -> int:
    return int(round(seconds / dt))


@dataclass
class Pulse:
    """``amplitude`` added to ``input`` for round(start/dt) <= k < round((start+length)/dt)."""
    input: str
    amplitude: float
    start: float
    length: float

    def add(self, k, t, dt):
        a, b = _index(self.start, dt), _index(self.start + self.length, dt)
        return np.where((k >= a) & (k < b), self.amplitude, 0.0)


@dataclass
class Step:
    """``value`` added to ``input`` from k >= round(start/dt) on."""
    input: str
    value: float
    start: float = 0.0

    def add(self, k, t, dt):
        return np.where(k >= _index(self.start, dt), self.value, 0.0)


@dataclass
class Sine:
    """amplitude * sin(2 pi f (t - start) + phase) added from k >= round(start/dt)."""
    input: str
    amplitude: float
    frequency_hz: float
    start: float = 0.0
    phase: float = 0.0

    def add(self, k, t, dt):
        on = k >= _index(self.start, dt)
        return np.where(on, self.amplitude * np.sin(2 * np.pi * self.frequency_hz * (t - self.start) + self.phase), 0.0)


@dataclass
class Table:
    """Piecewise-linear ``values`` at ``times`` (increasing), added to ``input``;
    the end values are held outside the table."""
    input: str
    times: np.ndarray
    values: np.ndarray

    def add(self, k, t, dt):
        return np.interp(t, self.times, self.values)


@dataclass
class RoadHeight:
    """The road under one wheel, sampled along the straight path: the height
    ``profile.height(s0 + speed * t_k)`` (``cycle_sim.world.road``) set on
    the wheel's road input, ``s0`` the contact's x at the start.  This is the
    input-schedule form of a road (a constant-speed run, the random-vibration
    view); the lockstep graph queries the road at the contact points every
    exchange instead, and both agree while the speed holds (tests)."""
    input: str
    profile: object
    s0: float
    speed: float

    def add(self, k, t, dt):
        t = np.asarray(t, dtype=float).reshape(-1)
        uniform = getattr(self.profile, "height_uniform", None)
        if uniform is not None and len(t) > 64 and np.array_equal(k, np.arange(len(t))):
            return uniform(self.s0, self.speed * dt, len(t))      # the whole run's samples at once
        return np.asarray(self.profile.height(self.s0 + self.speed * t), dtype=float).reshape(-1)


def road_parts(model, x0, inputs0, profile, speed) -> List[RoadHeight]:
    """One :class:`RoadHeight` per wheel with a road input, from the contact
    points at (x0, inputs0)."""
    from cycle_sim.model.poses import poses

    contacts = poses(model, np.asarray(x0, dtype=float), np.asarray(inputs0, dtype=float)).contacts
    parts = []
    for wheel, c in zip(model.wheels, contacts):
        if wheel.road_input is not None and wheel.road_input in model.inputs:
            parts.append(RoadHeight(wheel.road_input, profile, float(np.real(c["point"][0])), float(speed)))
    return parts


def parse_road(text: str, where: str = "--road") -> dict:
    """``KEY=VALUE[,KEY=VALUE...]`` (the keys of a scenario's ``road:`` block,
    e.g. ``type=iso8608,iso_class=B,seed=3``) as a validated road description."""
    import yaml

    from cycle_sim.world.road import road_spec

    spec = {}
    for item in filter(None, (i.strip() for i in text.split(","))):
        key, sep, value = item.partition("=")
        if not sep or not key.strip():
            raise ConfigError(f"{where} {text!r}: expected KEY=VALUE[,KEY=VALUE...], e.g. type=sine,amplitude=0.01,"
                              f"wavelength=5")
        try:
            spec[key.strip()] = yaml.safe_load(value.strip()) if value.strip() else ""
        except yaml.YAMLError:
            spec[key.strip()] = value.strip()
    if "type" in spec and spec["type"] is not None:
        spec["type"] = str(spec["type"])
    return road_spec(spec, where)


def read_table(path: str) -> List[Table]:
    """A CSV with a header row: ``t`` (s, increasing), then one column per input
    name (the values added to that input).  ConfigError naming the file."""
    p = Path(path)
    try:
        with open(p, newline="") as fh:
            rows = [r for r in csv.reader(fh) if r and not r[0].lstrip().startswith("#")]
    except OSError as err:
        raise ConfigError(f"input table {path}: cannot read ({err.strerror})") from None
    if len(rows) < 2:
        raise ConfigError(f"input table {path}: expected a header row (t, input names) and at least one data row")
    head = [h.strip() for h in rows[0]]
    if head[0] != "t" or len(head) < 2:
        raise ConfigError(f"input table {path}: header {head}: expected 't' first, then input names")
    try:
        data = np.array([[float(v) for v in r] for r in rows[1:]], dtype=float)
    except ValueError as err:
        raise ConfigError(f"input table {path}: {err}: expected numbers below the header") from None
    if data.shape[1] != len(head) or not np.all(np.isfinite(data)):
        raise ConfigError(f"input table {path}: expected {len(head)} finite numbers per row")
    if np.any(np.diff(data[:, 0]) <= 0):
        raise ConfigError(f"input table {path}: column t: expected increasing times")
    return [Table(name, data[:, 0].copy(), data[:, j].copy()) for j, name in enumerate(head[1:], start=1)]


@dataclass
class Schedule:
    """The held inputs ``base`` (model order ``names``) plus ``parts`` (pulses,
    steps, sines, tables), sampled every ``dt`` seconds (the RK4 step)."""
    names: Sequence[str]
    base: np.ndarray
    dt: float
    parts: list = field(default_factory=list)

    def __post_init__(self):
        self.base = np.asarray(self.base, dtype=float)
        self.step_ns = int(round(self.dt * 1e9))
        for p in self.parts:
            if p.input not in self.names:
                raise ConfigError(f"input {p.input!r} of the {type(p).__name__.lower()}: expected one of the "
                                  f"model's inputs {list(self.names)}")
        self._cols = [list(self.names).index(p.input) for p in self.parts]

    def times(self, n: int) -> np.ndarray:
        """t_k for k = 0..n-1, as the run computes them (k * step_ns / 1e9)."""
        return (np.arange(n, dtype=np.int64) * self.step_ns) / 1e9

    def rows(self, n: int) -> np.ndarray:
        """Inputs at samples 0..n-1, shape (n, n_inputs)."""
        k = np.arange(n, dtype=np.int64)
        t = self.times(n)
        U = np.tile(self.base, (n, 1))
        for j, p in zip(self._cols, self.parts):
            U[:, j] += p.add(k, t, self.dt)
        return U

    def __call__(self, t: float, x=None) -> np.ndarray:
        """The inputs at time t (a sample time): the Python input function."""
        k = int(round(t * 1e9 / self.step_ns))
        kk, tt = np.array([k]), np.array([t])
        u = self.base.copy()
        for j, p in zip(self._cols, self.parts):
            u[j] += float(p.add(kk, tt, self.dt)[0])
        return u
