"""The one place where the model's axes become the ROS topics' axes.

The model and every machine file use SAE axes (x forward, y right, z down);
ROS topics use REP-103 (x forward, y left, z up).  The two frames differ by a
half turn about x, ``C = diag(1, -1, -1)``:

* vectors and points:        v_rep = C v_sae
* rotation matrices:         R_rep = C R_sae C     (so roll keeps its sign,
                             pitch and yaw change sign)
* a scalar coordinate about/along an axis a (a joint angle, a torque about
  the joint, a force along a direction): the REP-103 axis of the joint is
  C a, oriented so that its largest component is positive (a steer axis
  points up and back, a wheel axle to the left); the scalar is multiplied by
  the resulting sign (``axis_sign``).  Steer, yaw, pitch, wheel spins, the
  swing arm angle and the fork travel coordinate therefore change sign; roll,
  rider lean and frame twist do not.

``state_signs``, ``input_signs`` and ``output_signs`` give these signs per
named quantity of a model (one +-1 per name): the arrays on /cycle/state and
/cycle/outputs are the model's values times these signs, which the bag's
/cycle/model description also records, so the model state is recovered
exactly (a sign flip is exact in floating point).

Pure numpy: no rclpy import, so the analysis layer and the tests use it too.
"""
from __future__ import annotations

import math
from typing import Any, Dict, List, Mapping, Sequence, Tuple

import numpy as np

#: SAE -> REP-103 (and back: C is its own inverse).
C = np.diag([1.0, -1.0, -1.0])

#: Tyre output / state suffixes whose axis is lateral (y) or normal (z):
#: side force, moment about the road normal, slip and camber angles.
_FLIPPED_TYRE_SUFFIXES = ("Fy", "Fy_N", "Mz", "Mz_Nm", "alpha_rad", "camber_rad")
#: Tyre quantities along x or without direction (loads are magnitudes).
_KEPT_TYRE_SUFFIXES = ("Fx", "Fx_N", "Mx_Nm", "Fz_N", "kappa", "Fcheck_N", "lift", "deflection_m",
                       "vx_m_s", "slip_power_W", "moment_power_W")


def vector(v_sae) -> np.ndarray:
    """A vector or point in model (SAE) axes -> REP-103 axes."""
    v = np.real(np.asarray(v_sae, dtype=complex if np.iscomplexobj(v_sae) else float))
    return C @ v


def rotation(R_sae) -> np.ndarray:
    """A rotation (body -> world) in SAE axes -> the same physical rotation in REP-103."""
    return C @ np.real(np.asarray(R_sae)) @ C


def quaternion(R) -> Tuple[float, float, float, float]:
    """(x, y, z, w) of a rotation matrix, w >= 0 (Shepperd's method, stable)."""
    (r00, r01, r02), (r10, r11, r12), (r20, r21, r22) = R if isinstance(R, tuple) else np.asarray(R, float).tolist()
    tr = r00 + r11 + r22
    if tr > 0:
        s = 2.0 * math.sqrt(1.0 + tr)
        w, x, y, z = 0.25 * s, (r21 - r12) / s, (r02 - r20) / s, (r10 - r01) / s
    elif r00 > r11 and r00 > r22:
        s = 2.0 * math.sqrt(1.0 + r00 - r11 - r22)
        w, x, y, z = (r21 - r12) / s, 0.25 * s, (r01 + r10) / s, (r02 + r20) / s
    elif r11 > r22:
        s = 2.0 * math.sqrt(1.0 + r11 - r00 - r22)
        w, x, y, z = (r02 - r20) / s, (r01 + r10) / s, 0.25 * s, (r12 + r21) / s
    else:
        s = 2.0 * math.sqrt(1.0 + r22 - r00 - r11)
        w, x, y, z = (r10 - r01) / s, (r02 + r20) / s, (r12 + r21) / s, 0.25 * s
    norm = math.sqrt(x * x + y * y + z * z + w * w)
    if w < 0:
        norm = -norm
    return x / norm, y / norm, z / norm, w / norm


def heading(q) -> Tuple[float, float, float]:
    """The x axis (first column of the rotation) of a unit quaternion (x, y, z, w), scalar
    math: the road query's heading of a contact frame, per wheel per exchange."""
    qx, qy, qz, qw = q
    return 1 - 2 * (qy * qy + qz * qz), 2 * (qx * qy + qz * qw), 2 * (qx * qz - qy * qw)


def matrix_from_quaternion(x, y, z, w) -> np.ndarray:
    """Rotation matrix of a unit quaternion (x, y, z, w)."""
    return np.array([
        [1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
        [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
        [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)]])


def quaternion_z_to(normal) -> Tuple[float, float, float, float]:
    """Quaternion of the smallest rotation taking +z to the unit vector ``normal`` (REP-103)."""
    nx, ny, nz = (float(v) for v in normal)       # scalar math: called per wheel per exchange
    norm = math.sqrt(nx * nx + ny * ny + nz * nz)
    nx, ny, nz = nx / norm, ny / norm, nz / norm
    # half-way vector h between z and n: q = (z x h, z . h)
    hx, hy, hz = nx, ny, nz + 1.0
    hn = math.sqrt(hx * hx + hy * hy + hz * hz)
    if hn < 1e-12:   # n = -z: any half turn about a horizontal axis
        return 1.0, 0.0, 0.0, 0.0
    return -hy / hn, hx / hn, 0.0, hz / hn


def axis_sign(axis_sae) -> float:
    """+1 or -1: the sign a scalar about/along ``axis_sae`` takes on the topics.

    The REP-103 axis is C a flipped so that its largest component is positive.
    """
    a = C @ np.real(np.asarray(axis_sae, dtype=float))
    k = int(np.argmax(np.abs(a)))
    return 1.0 if a[k] > 0 else -1.0


def coordinate_signs(model) -> List[float]:
    """One sign per generalised coordinate (and its speed) of ``model``."""
    signs = [1.0] * model.n
    for b in model.bodies:
        if b.joint == "planar":
            cx, cy, cz, cpsi = model.planar_cols
            signs[cx] = 1.0
            signs[cy] = -1.0
            if cz is not None:
                signs[cz] = -1.0
            signs[cpsi] = -1.0          # yaw about z (down) -> about z (up)
        elif b.joint in ("revolute", "prismatic") and b.cols:
            signs[b.cols[0]] = axis_sign(b.axis)
    return signs


def _tyre_sign(name: str) -> float | None:
    for suffix in _FLIPPED_TYRE_SUFFIXES:
        if name.endswith("_" + suffix):
            return -1.0
    for suffix in _KEPT_TYRE_SUFFIXES:
        if name.endswith("_" + suffix):
            return 1.0
    return None


def state_signs(model) -> Tuple[List[float], List[str]]:
    """Signs of ``model.state_names`` and the names no rule classified (kept, +1)."""
    coord = coordinate_signs(model)
    signs = list(coord) + [coord[k] for k in model.indep]
    unknown = []
    for name in model.aux_names:
        s = _tyre_sign(name)   # tyre relaxation states (Fy, Mz)
        if s is None:
            unknown.append(name)
            s = 1.0
        signs.append(s)
    return signs, unknown


def input_signs(model) -> Tuple[List[float], List[str]]:
    """Signs of ``model.inputs``: a torque takes the sign of its joint or axis;
    road heights are already positive up."""
    from cycle_sim.model.forces import BodyPointForce, BodyTorque, JointTorque

    coord = coordinate_signs(model)
    signs: Dict[int, float] = {}
    for w in model.wheels:
        if w.road_input is not None and w.road_input in model.inputs:
            signs[model.inputs.index(w.road_input)] = 1.0
    for elem in model.forces:
        idx = getattr(elem, "input", None)
        if idx is None or idx in signs:
            continue
        if isinstance(elem, JointTorque):
            signs[idx] = coord[elem.coord] * float(np.sign(elem.gain) or 1.0)
        elif isinstance(elem, (BodyTorque, BodyPointForce)) and hasattr(elem, "axis"):
            signs[idx] = axis_sign(elem.axis)
    unknown = [nm for i, nm in enumerate(model.inputs) if i not in signs]
    return [signs.get(i, 1.0) for i in range(len(model.inputs))], unknown


def output_signs(model, names: Sequence[str]) -> Tuple[List[float], List[str]]:
    """Signs of the named outputs (force elements, tyres, speeds, inputs)."""
    from cycle_sim.model.forces import (Aerodynamic, JointSpringDamper, JointTorque, LineSpringDamper,
                                        TravelOutput)

    coord = coordinate_signs(model)
    known: Dict[str, float] = {}
    for k, nm in enumerate(model.speed_names):
        known[nm] = coord[k]
    in_signs, _ = input_signs(model)
    for nm, s in zip(model.inputs, in_signs):
        known[nm] = s
    for elem in model.forces:
        outs = list(getattr(elem, "output_names", []) or [])
        if not outs:
            continue
        if isinstance(elem, (JointSpringDamper, JointTorque)):
            for nm in outs:
                known[nm] = coord[elem.coord]
        elif isinstance(elem, (Aerodynamic, LineSpringDamper, TravelOutput)):
            for nm in outs:        # magnitudes along the element's own line
                known[nm] = 1.0
    for tyre in model.tyres:
        for nm in getattr(tyre, "output_names", []) or []:
            s = _tyre_sign(nm)
            if s is not None:
                known[nm] = s
    signs, unknown = [], []
    for nm in names:
        if nm == "time":
            signs.append(1.0)
        elif nm in known:
            signs.append(known[nm])
        else:
            unknown.append(nm)
            signs.append(1.0)
    return signs, unknown


def floating_base(model) -> Tuple[int, List[int]]:
    """(base body index, coordinates of the floating-base chain).

    The base is the first body with mass along the chain from the root (SL2001's
    main frame, the Sharp models' rear frame); the coordinates of the joints
    from the root to it (x, y, z, yaw, roll, pitch) are the pose on
    /cycle/odom, every other coordinate is a joint on /cycle/joint_states.
    """
    current = next(b for b in model.bodies if b.parent < 0)
    chain: List[int] = [current.index]
    while not current.mass:
        children = [b for b in model.bodies if b.parent == current.index]
        if not children:
            break
        current = children[0]
        chain.append(current.index)
    base = chain[-1]
    cols: List[int] = []
    for i in chain:
        cols.extend(model.bodies[i].cols)
    return base, cols


class TopicView:
    """Everything the dynamics node publishes, computed from model quantities.

    Arrays on /cycle/state and /cycle/outputs start with the time (s) and
    carry the model's values times the REP-103 signs; names are the model's.
    """

    def __init__(self, model) -> None:
        self.model = model
        self.state_signs, unknown_s = state_signs(model)
        self.input_signs, unknown_i = input_signs(model)
        extra_speeds = [nm for nm in model.speed_names if nm not in model.state_names]
        names = list(model.inputs) + list(model.output_names) + extra_speeds
        seen, self.output_keys = set(), []
        for nm in names:
            if nm not in seen:
                seen.add(nm)
                self.output_keys.append(nm)
        self.output_signs, unknown_o = output_signs(model, self.output_keys)
        self.unclassified = sorted(set(unknown_s) | set(unknown_i) | set(unknown_o))
        self.state_names = ["time"] + list(model.state_names)
        self.output_names = ["time"] + self.output_keys
        self._ssign = np.array(self.state_signs)
        self._isign = np.array(self.input_signs)
        self._osign = np.array(self.output_signs)
        self._plans: Dict[Tuple[str, ...], np.ndarray] = {}
        self.base, base_cols = floating_base(model)
        self.joint_cols = [k for k in range(model.n) if k not in base_cols]
        self.joint_names = [model.coord_names[k] for k in self.joint_cols]
        coord = coordinate_signs(model)
        self._jsign = np.array([coord[k] for k in self.joint_cols])
        self.wheel_names = [w.name for w in model.wheels]
        self.base_name = model.bodies[self.base].name

    # -- arrays
    def state(self, t: float, x) -> List[float]:
        return [float(t)] + (self._ssign * np.real(np.asarray(x, dtype=float))).tolist()

    def state_from_topic(self, data: Sequence[float]) -> Tuple[float, np.ndarray]:
        """Inverse of :meth:`state`: (t, x in model axes)."""
        return float(data[0]), self._ssign * np.asarray(data[1:], dtype=float)

    def outputs(self, t: float, inputs, outputs: Mapping[str, Any]) -> List[float]:
        outputs = outputs or {}
        keys = tuple(outputs)
        plan = self._plans.get(keys)
        if plan is None:      # per set of output names (one per run): where each entry comes from
            where = {k: i for i, k in enumerate(keys)}
            where.update({k: len(keys) + j for j, k in enumerate(self.model.inputs)})   # inputs win
            nan = len(keys) + len(self.model.inputs)
            plan = self._plans[keys] = np.array([where.get(k, nan) for k in self.output_keys], dtype=np.intp)
        src = np.array([*outputs.values(), *np.asarray(inputs, dtype=float).tolist(), np.nan])
        return [float(t)] + (self._osign * np.real(src[plan])).tolist()

    def inputs_to_model(self, commands: Mapping[str, float]) -> Dict[str, float]:
        """Commands named by model input, topic signs -> model signs."""
        out = {}
        for name, value in commands.items():
            if name in self.model.inputs:
                out[name] = float(value) * self.input_signs[self.model.inputs.index(name)]
            else:
                out[name] = float(value)     # Simulator.compose_inputs names the unknown input
        return out

    def inputs_to_topic(self, inputs) -> Dict[str, float]:
        return {nm: float(v) * s for nm, v, s in zip(self.model.inputs, np.asarray(inputs, float), self.input_signs)}

    # -- geometry
    def contacts(self, geometry: Sequence[Mapping[str, np.ndarray]]) -> List[Tuple[np.ndarray, Tuple]]:
        """[(position, quaternion)] of each contact frame in REP-103: x along the
        wheel's heading, y to its left, z the road normal up."""
        poses = []
        for g in geometry:
            (lx, ly, lz), (ax, ay, az), (nx, ny, nz) = g["long"].tolist(), g["lat"].tolist(), g["normal"].tolist()
            # columns C long, -C lat, -C normal, with C = diag(1, -1, -1)
            R = ((lx, -ax, -nx), (-ly, ay, ny), (-lz, az, nz))
            poses.append((C @ g["point"], quaternion(R)))
        return poses

    def odometry(self, ev) -> Dict[str, Any]:
        """Pose of the base body (world, REP-103) and its twist in the body frame."""
        kin = ev.kin
        b = self.base
        R = np.real(kin.R[b])
        p = np.real(kin.t[b])
        v_world = np.real(kin.velocity(b, kin.t[b]))
        w_world = np.real(kin.V[b][:3])
        return {"position": C @ (p + np.real(kin.offset)), "orientation": quaternion(rotation(R)),
                "linear": C @ (R.T @ v_world), "angular": C @ (R.T @ w_world)}

    def joints(self, x, u_full) -> Tuple[List[str], List[float], List[float]]:
        q = np.real(np.asarray(x, dtype=float))[:self.model.n]
        u = np.real(np.asarray(u_full))
        pos = (self._jsign * q[self.joint_cols]).tolist()
        vel = (self._jsign * u[self.joint_cols]).tolist()
        return self.joint_names, pos, vel


def model_description(view, overrides, initial, integration, **extra):
    """The self-description a run publishes on /cycle/model (and writes into its bag):
    the machine and its parameters, the topic signs, the start and the integration,
    enough for the analysis to rebuild the exact model from a bag alone."""
    m = view.model
    return {
        "cycle_sim_model": 1, "machine": m.name, "overrides": dict(overrides),
        "frames": {"model": "SAE (x forward, y right, z down)", "topics": "REP-103 (x forward, y left, z up)",
                   "arrays": "topic value = sign * model value (state_signs, input_signs, output_signs)"},
        "state_names": list(m.state_names), "state_signs": view.state_signs,
        "input_names": list(m.inputs), "input_signs": view.input_signs,
        "output_names": view.output_keys, "output_signs": view.output_signs,
        "unclassified_signs": view.unclassified,
        "wheels": view.wheel_names, "base_body": view.base_name, "joint_names": view.joint_names,
        "initial": dict(initial, inputs_topic=view.inputs_to_topic(initial["inputs0"])),
        "integration": integration,
        **extra,
        "parameters": dict(m.parameters), "description": m.description,
    }
