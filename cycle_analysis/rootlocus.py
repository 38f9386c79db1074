"""Root loci: modes tracked across a sweep of speed, roll angle or a parameter.

Each point is a fresh operating point: the machine at that speed (Sharp
models rebuild with their speed parameter), at its exact straight-running
state or, when rolled or for free machines, at the Newton trim; linearised
there; eigenvalues followed continuously by ``track_modes``.  Along a speed
sweep every point's modes are named from its own eigenvectors (modes do
change identity: two capsize roots become the weave); along a roll sweep the
names found upright are carried along each track, because in a turn the
in-plane and lateral modes couple and participation alone becomes ambiguous.
"""
from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from cycle_sim.errors import ConfigError
from cycle_sim.model.equilibrium import operating_state
from cycle_sim.model.operating import check_speed, model_at_speed

from cycle_analysis.linearisation import linearise, state_matrices
from cycle_analysis.modal import modes, modes_of_matrices, track_modes
from cycle_sim.model.trim import trim


def parse_range(text, what="speeds"):
    """'START:STOP:STEP' (inclusive of STOP when it falls on the grid) or 'V1,V2,...'."""
    try:
        if ":" in str(text):
            start, stop, step = (float(v) for v in str(text).split(":"))
            if step <= 0 or stop < start:
                raise ValueError
            count = int(np.floor((stop - start) / step + 1e-9)) + 1
            return start + step * np.arange(count)
        return np.array([float(v) for v in str(text).split(",")])
    except ValueError:
        raise ConfigError(f"--{what} {text!r}: expected START:STOP:STEP with STEP > 0 and STOP >= START, or a comma-separated list") from None


@dataclass
class RootLocus:
    machine: str
    parameter: str                # "speed" | "roll" | a machine parameter name
    values: np.ndarray
    tracks: np.ndarray            # (n_points, n_eigenvalues) complex, columns are tracks
    names: list                   # per track, per point name
    mode_lists: list = field(default_factory=list)   # per point, list of Mode
    speed: float | None = None
    roll: float | None = None

    @property
    def speeds(self):
        return self.values

    def track_name(self, j):
        counts = {}
        for nm in self.names[j]:
            counts[nm] = counts.get(nm, 0) + 1
        return max(counts, key=counts.get)

    def as_dict(self):
        return {
            "machine": self.machine, "parameter": self.parameter, "values": self.values.tolist(),
            "speed": self.speed, "roll_rad": self.roll,
            **({"speeds": self.values.tolist()} if self.parameter == "speed" else {}),
            "tracks": [{"name": self.track_name(j), "names": self.names[j],
                        "eigenvalues": [[float(v.real), float(v.imag)] for v in self.tracks[:, j]]}
                       for j in range(self.tracks.shape[1])],
            "modes": [[m.as_dict() for m in ml] for ml in self.mode_lists],
        }


def operating_point(model, speed, roll=0.0, guess=None):
    """(x, inputs) of straight running or steady cornering at (speed, roll)."""
    if roll == 0.0 and guess is None:
        return operating_state(model, speed)
    if guess is None:
        guess = operating_state(model, speed)
    tr = trim(model, speed, roll, x_guess=guess[0], inputs_guess=guess[1])
    return tr.x, tr.inputs


def straight_running_modes(machine, speed, overrides=None, edits=None, roll=0.0):
    """Model, linear model and modes at (speed, roll).

    Rolled states are reached from upright in steps and the upright names are
    carried along (see the module docstring).
    """
    if roll:
        locus = root_locus(machine, np.linspace(0.0, roll, 4), parameter="roll", speed=speed,
                           overrides=overrides, edits=edits)
        return locus._last_model, locus._last_lin, locus.mode_lists[-1]
    model = model_at_speed(machine, speed, overrides=overrides, edits=edits)
    x0, u0 = operating_state(model, speed)
    lin = linearise(model, x0, u0)
    return model, lin, modes(lin)


def _predicted(solved, speed):
    """A start for the steady state at ``speed``: the last one, or the line
    through the last two, extrapolated."""
    from dataclasses import replace

    if len(solved) < 2 or solved[-1].speed == solved[-2].speed:
        return solved[-1] if solved else None
    a, b = solved[-2], solved[-1]
    w = (speed - b.speed) / (b.speed - a.speed)
    return replace(b, x=b.x + w * (b.x - a.x), drive_torque=b.drive_torque + w * (b.drive_torque - a.drive_torque))


def _upright_speed_sweep(machine, values, overrides, edits, progress):
    """Straight-running speed sweep of a machine whose model does not depend
    on the speed: one model, each point's steady state started from the
    previous one, the linearisations and eigen-decompositions batched.
    None for machines rebuilt per speed (the Sharp models' speed parameter)."""
    from cycle_sim.model.equilibrium import straight_running
    from cycle_sim.model.operating import check_speed, straight_running_states

    model = model_at_speed(machine, float(values[0]), overrides=overrides, edits=edits)
    if model.speed_parameter:
        return None
    if model.constraints:
        # exact kinematic states, all speeds at once
        states = straight_running_states(model, values)
        inputs = np.zeros((len(states), len(model.inputs)))
        for i in range(len(values) if progress else 0):
            progress(i + 1, len(values))
    else:
        states, inputs, solved = [], [], []
        for i, v in enumerate(values):
            v = float(v)
            check_speed(model, v)
            steady = straight_running(model, v, guess=_predicted(solved, v))
            solved.append(steady)
            states.append(steady.x)
            inputs.append(steady.inputs)
            if progress:
                progress(i + 1, len(values))
    A, state_names, last = state_matrices(model, states, inputs)
    lam, vec = np.linalg.eig(A)
    mode_lists = modes_of_matrices(A, state_names, eig=(lam, vec))
    return model, last, list(lam), list(vec), mode_lists


def root_locus(machine, values, parameter="speed", speed=None, roll=0.0, overrides=None, edits=None, progress=None):
    """Sweep ``parameter`` ("speed", "roll" or a machine parameter) over ``values``."""
    if parameter == "speed" and not roll and len(values):
        fast = _upright_speed_sweep(machine, values, overrides, edits, progress)
        if fast is not None:
            model, lin, eigs, vecs, mode_lists = fast
            return _locus(model.name, values, parameter, speed, roll, eigs, vecs, mode_lists, model, lin)
    eigs, vecs, mode_lists, name = [], [], [], str(machine)
    guess, model, lin = None, None, None
    for i, v in enumerate(values):
        v = float(v)
        ov = dict(overrides or {})
        if parameter == "speed":
            sp, phi = v, roll
        elif parameter == "roll":
            sp, phi = speed, v
        else:
            sp, phi = speed, roll
            ov[parameter] = v
        if model is None or (parameter != "roll" and not (parameter == "speed" and not model.speed_parameter)):
            # a roll sweep keeps one model, and so does a speed sweep of a machine
            # whose parameters do not depend on speed (same model, same kernel)
            model = model_at_speed(machine, sp, overrides=ov, edits=edits)
        elif parameter == "speed":
            check_speed(model, sp)
        x0, u0 = operating_point(model, sp, phi, guess if parameter == "roll" else None)
        guess = (x0, u0)
        lin = linearise(model, x0, u0)
        name = model.name
        lam, vec = np.linalg.eig(lin.A)
        eigs.append(lam)
        vecs.append(vec)
        mode_lists.append(modes(lin))
        if progress:
            progress(i + 1, len(values))
    return _locus(name, values, parameter, speed, roll, eigs, vecs, mode_lists, model, lin)


def _locus(name, values, parameter, speed, roll, eigs, vecs, mode_lists, model, lin):
    tracks = track_modes(eigs, vecs)
    # each track point takes the name of the nearest mode (modes have im >= 0)
    npts, width = len(mode_lists), max((len(ml) for ml in mode_lists), default=0)
    lam = np.full((npts, max(width, 1)), np.inf, dtype=complex)      # padding is never nearest
    label = np.empty((npts, max(width, 1)), dtype=object)
    for p, ml in enumerate(mode_lists):
        lam[p, :len(ml)] = [m.eigenvalue for m in ml]
        label[p, :len(ml)] = [m.name for m in ml]
    targets = tracks.real + 1j * np.abs(tracks.imag)
    nearest = np.argmin(np.abs(lam[:, None, :] - targets[:, :, None]), axis=2)
    names = np.take_along_axis(label, nearest, axis=1).T.tolist()
    if parameter != "speed":
        # carry the names of the first point along each track, and rename the
        # modes of every point accordingly
        from cycle_analysis.continuation import carry_names
        names = [[nm] * len(values) for nm in carry_names(tracks, list(mode_lists[0]), mode_lists)]
    locus = RootLocus(name, parameter, np.asarray(values, float), tracks, names, mode_lists,
                      speed if parameter != "speed" else None, roll if parameter != "roll" else None)
    locus._last_model, locus._last_lin = model, lin
    return locus
