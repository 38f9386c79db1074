"""Deterministic CDR serialization of the messages the simulation nodes publish.

rclpy serializes through Fast CDR, which skips alignment gaps without writing
them: the padding bytes inside a message are whatever the reused buffer held
before, so two runs with identical content can publish different bytes.  The
simulation nodes therefore publish pre-serialized bytes from the project's
pure-Python encoder (``cycle_sim.bag.cdr_encoder``, gaps written as zeros) with
``publisher.publish(bytes)``; the content is the same, the bytes are a
function of it alone, and lockstep bags are identical byte for byte.

Messages are given as plain dicts (field -> value, nested dicts, lists).
"""
from __future__ import annotations

import struct
from functools import lru_cache
from typing import Any, Callable, Dict, Mapping, Tuple

import numpy as np

from cycle_sim.bag.cdr_encoder import encoder_for
from cycle_sim.bag.msgdefs import message_definition


@lru_cache(maxsize=None)
def encoder(type_name: str) -> Callable[[Mapping[str, Any]], bytes]:
    """The CDR encoder of 'pkg/msg/Type' (dict -> bytes with the 4-byte encapsulation header)."""
    return encoder_for(type_name, message_definition(type_name))


def encode(type_name: str, message: Mapping[str, Any]) -> bytes:
    return bytes(encoder(type_name)(message))


def header(t_ns: int, frame_id: str = "") -> Dict[str, Any]:
    return {"stamp": {"sec": int(t_ns // 1_000_000_000), "nanosec": int(t_ns % 1_000_000_000)},
            "frame_id": frame_id}


def point(p) -> Dict[str, float]:
    return {"x": float(p[0]), "y": float(p[1]), "z": float(p[2])}


def quaternion(q) -> Dict[str, float]:
    return {"x": float(q[0]), "y": float(q[1]), "z": float(q[2]), "w": float(q[3])}


def to_plain(msg: Any, type_name: str = "") -> Any:
    """An rclpy message object as nested dicts/lists (byte fields as ints), for ``encode``."""
    fields = getattr(msg, "get_fields_and_field_types", None)
    if fields is not None:
        return {name: to_plain(getattr(msg, name), ftype) for name, ftype in fields().items()}
    if isinstance(msg, (bytes, bytearray)):
        if type_name in ("byte", "octet", "char"):
            return msg[0]
        return list(msg)
    if hasattr(msg, "tolist"):
        msg = msg.tolist()
    if isinstance(msg, (list, tuple)):
        inner = type_name[type_name.find("<") + 1:type_name.rfind(">")].split(",")[0] if "<" in type_name \
            else type_name.split("[")[0]
        return [to_plain(v, inner) for v in msg]
    return msg


# ---------------------------------------------------------------------- fast paths
# The per-exchange messages, written directly (the generic encoder spends about
# 1 ms per exchange in Python on them).  Plain CDR, little endian: alignment to
# the field size (8 for float64) counted from the end of the 4-byte
# encapsulation header, gaps zero.  tests/test_control_road.py checks every
# one against the generic encoder byte for byte.
_HEADER = b"\x00\x01\x00\x00"


class _Writer:
    __slots__ = ("buf",)

    def __init__(self) -> None:
        self.buf = bytearray()

    def align(self, n: int) -> None:
        pad = -len(self.buf) % n
        if pad:
            self.buf += b"\0" * pad

    def u32(self, v: int) -> None:
        self.align(4)
        self.buf += struct.pack("<I", v)

    def stamp(self, t_ns: int) -> None:
        self.align(4)
        self.buf += struct.pack("<iI", int(t_ns // 1_000_000_000), int(t_ns % 1_000_000_000))

    def string(self, s: str) -> None:
        data = s.encode("utf-8")
        self.u32(len(data) + 1)
        self.buf += data + b"\0"

    def f64s(self, values, count: bool = True) -> None:
        n = len(values)
        if count:
            self.u32(n)
        if n:
            self.align(8)
            self.buf += struct.pack(f"<{n}d", *values)

    def header(self, t_ns: int, frame_id: str) -> None:
        self.stamp(t_ns)
        self.string(frame_id)

    def bytes(self) -> bytes:
        return _HEADER + bytes(self.buf)


def clock_bytes(t_ns: int) -> bytes:
    w = _Writer()
    w.stamp(t_ns)
    return w.bytes()


def float64_array_bytes(data) -> bytes:
    """std_msgs/Float64MultiArray with an empty layout: encapsulation, dim count 0,
    data_offset 0, count, 4 bytes of padding (the values 8-aligned in the CDR body),
    then the values.  One pack per message: it is on /cycle/state and /cycle/outputs
    at every exchange."""
    n = len(data)
    return _HEADER + _F64_HEAD.pack(0, 0, n) + (b"\0\0\0\0" + struct.pack(f"<{n}d", *data) if n else b"")


def labelled_layout(label: str, size: int) -> bytes:
    """The bytes after the encapsulation header of a Float64MultiArray layout with
    one dimension (label, size, stride = size) and data_offset 0, up to the data count."""
    w = _Writer()
    w.u32(1)
    w.string(label)
    w.u32(size)
    w.u32(size)
    w.u32(0)
    return bytes(w.buf)


def relabel_float64_array(unlabelled: bytes, layout: bytes) -> bytes:
    """``float64_array_bytes`` output with ``layout`` (``labelled_layout``) in place of
    the empty one: count and values copied, the values realigned to 8."""
    count = unlabelled[12:16]
    head = layout + count
    if len(unlabelled) <= 20:
        return _HEADER + head                       # no values: no alignment either
    pad = b"\x00" * (-len(head) % 8)
    return _HEADER + head + pad + unlabelled[20:]


def tf_message_bytes(t_ns: int, transforms) -> bytes:
    """tf2_msgs/TFMessage from [(parent, child, translation (3,), rotation xyzw (4,))], all
    stamped t_ns (the generic encoder takes ~2 ms for a machine's tree; this ~50 us).
    Equal byte for byte to the generic encoder (tests/test_ros_user.py)."""
    w = _Writer()
    w.u32(len(transforms))
    for parent, child, p, q in transforms:
        w.header(t_ns, parent)
        w.string(child)
        w.f64s([float(p[0]), float(p[1]), float(p[2]), float(q[0]), float(q[1]), float(q[2]), float(q[3])],
               count=False)
    return w.bytes()


def pose_array_bytes(t_ns: int, frame_id: str, poses) -> bytes:
    """geometry_msgs/PoseArray from [(position (3,), quaternion (x, y, z, w))]."""
    w = _Writer()
    w.header(t_ns, frame_id)
    w.u32(len(poses))
    if poses:
        w.align(8)
        w.buf += struct.pack(f"<{7 * len(poses)}d", *[float(v) for p, q in poses
                                                      for v in (p[0], p[1], p[2], q[0], q[1], q[2], q[3])])
    return w.bytes()


_JOINT_HEADS: Dict[Tuple[str, Tuple[str, ...]], bytes] = {}


def joint_state_bytes(t_ns: int, frame_id: str, names, position=(), velocity=(), effort=()) -> bytes:
    key = (frame_id, tuple(names))
    head = _JOINT_HEADS.get(key)
    if head is None:          # frame and names: the same every exchange, encoded once
        w = _Writer()
        w.header(0, frame_id)
        w.u32(len(names))
        for n in names:
            w.string(n)
        head = bytes(w.buf[8:])
        if len(_JOINT_HEADS) < 64:
            _JOINT_HEADS[key] = head
    w = _Writer()
    w.stamp(t_ns)
    w.buf += head
    for values in (position, velocity, effort):
        w.f64s([float(v) for v in values])
    return w.bytes()


def odometry_bytes(t_ns: int, frame_id: str, child_frame_id: str, position, orientation, linear, angular,
                   pose_covariance=None, twist_covariance=None) -> bytes:
    w = _Writer()
    w.header(t_ns, frame_id)
    w.string(child_frame_id)
    w.f64s([float(v) for v in (*position, *orientation)], count=False)
    w.f64s([float(v) for v in (pose_covariance if pose_covariance is not None else [0.0] * 36)], count=False)
    w.f64s([float(v) for v in (*linear, *angular)], count=False)
    w.f64s([float(v) for v in (twist_covariance if twist_covariance is not None else [0.0] * 36)], count=False)
    return w.bytes()


# ---------------------------------------------------------------------- fast decoding
# The messages the nodes take per exchange, read from the raw bytes of a
# ``raw=True`` subscription (rclpy's conversion to Python message objects
# costs tens of microseconds per message).  Either byte order; alignment
# counted from the end of the encapsulation header, as the encoder above.


class CdrError(ValueError):
    """Bytes that are not a valid CDR encoding of the expected message."""


class _Reader:
    __slots__ = ("buf", "pos", "end")

    def __init__(self, data: bytes, type_name: str) -> None:
        if len(data) < 4 or data[0] != 0 or data[1] not in (0, 1):
            raise CdrError(f"{type_name}: not a plain CDR payload (encapsulation header {bytes(data[:4])!r})")
        self.buf = data
        self.pos = 4
        self.end = "<" if data[1] == 1 else ">"

    def align(self, n: int) -> None:
        self.pos += -(self.pos - 4) % n

    def u32(self) -> int:
        self.align(4)
        (v,) = struct.unpack_from(self.end + "I", self.buf, self.pos)
        self.pos += 4
        return v

    def stamp(self) -> int:
        self.align(4)
        sec, nsec = struct.unpack_from(self.end + "iI", self.buf, self.pos)
        self.pos += 8
        return sec * 1_000_000_000 + nsec

    def string(self) -> str:
        n = self.u32()
        if n == 0 or self.pos + n > len(self.buf):
            raise CdrError("string length out of range")
        s = self.buf[self.pos:self.pos + n - 1].decode("utf-8")
        self.pos += n
        return s

    def f64s(self, n: int = -1):
        if n < 0:
            n = self.u32()
        if n == 0:
            return np.zeros(0)
        self.align(8)
        if self.pos + 8 * n > len(self.buf):
            raise CdrError(f"{n} float64 values run past the end of the message")
        arr = np.frombuffer(self.buf, dtype=self.end + "f8", count=n, offset=self.pos)
        self.pos += 8 * n
        return arr.astype(float)


def _decoding(type_name: str, fn: Callable[[_Reader], Any], data: bytes) -> Any:
    try:
        return fn(_Reader(data, type_name))
    except CdrError:
        raise
    except (struct.error, UnicodeDecodeError, ValueError, IndexError) as err:
        raise CdrError(f"{type_name}: malformed message ({err})") from None


_F64_HEAD = struct.Struct("<III")          # empty layout.dim, data_offset, data count
_STAMP_LEN = struct.Struct("<iII")         # header stamp, frame_id length


def decode_float64_array(data: bytes):
    """std_msgs/Float64MultiArray -> its data (numpy); the layout is skipped."""
    if len(data) >= 16 and data[:2] == b"\x00\x01":
        dims, _, n = _F64_HEAD.unpack_from(data, 4)
        if dims == 0 and len(data) == 20 + 8 * n:       # what the simulation nodes write
            return np.frombuffer(data, dtype="<f8", count=n, offset=20).copy() if n else np.zeros(0)
        if dims == 1:                                    # labelled (relabel_float64_array)
            (m,) = struct.unpack_from("<I", data, 8)
            pos = 12 + m
            pos += -(pos - 4) % 4
            if m and pos + 16 <= len(data):
                (n,) = struct.unpack_from("<I", data, pos + 12)
                start = pos + 16 + (-(pos + 16 - 4) % 8 if n else 0)
                if len(data) == start + 8 * n:
                    return np.frombuffer(data, dtype="<f8", count=n, offset=start).copy() if n else np.zeros(0)

    def read(r: _Reader):
        for _ in range(r.u32()):          # layout.dim: label, size, stride
            r.string()
            r.u32()
            r.u32()
        r.u32()                            # layout.data_offset
        return r.f64s()
    return _decoding("std_msgs/msg/Float64MultiArray", read, data)


def decode_string(data: bytes) -> str:
    """std_msgs/String -> its text."""
    return _decoding("std_msgs/msg/String", lambda r: r.string(), data)


def decode_pose_array(data: bytes):
    """geometry_msgs/PoseArray -> (stamp ns, frame_id, array (n, 7): x y z qx qy qz qw)."""
    if len(data) >= 16 and data[:2] == b"\x00\x01":
        sec, nsec, m = _STAMP_LEN.unpack_from(data, 4)
        pos = 16 + m
        if 0 < m and pos + 4 <= len(data) and data[pos - 1] == 0:
            pos += -(pos - 4) % 4
            (n,) = struct.unpack_from("<I", data, pos)
            pos += 4
            pos += -(pos - 4) % 8
            if len(data) == pos + 56 * n:
                try:
                    frame = data[16:16 + m - 1].decode("utf-8")
                except UnicodeDecodeError:
                    frame = None
                if frame is not None:
                    arr = np.frombuffer(data, dtype="<f8", count=7 * n, offset=pos).reshape(n, 7).copy()
                    return sec * 1_000_000_000 + nsec, frame, arr

    def read(r: _Reader):
        t_ns = r.stamp()
        frame = r.string()
        n = r.u32()
        return t_ns, frame, r.f64s(7 * n).reshape(n, 7)
    return _decoding("geometry_msgs/msg/PoseArray", read, data)


def decode_joint_state(data: bytes):
    """sensor_msgs/JointState -> (stamp ns, frame_id, names, position, velocity, effort)."""
    def read(r: _Reader):
        t_ns = r.stamp()
        frame = r.string()
        names = [r.string() for _ in range(r.u32())]
        return (t_ns, frame, names, r.f64s(), r.f64s(), r.f64s())
    return _decoding("sensor_msgs/msg/JointState", read, data)


def marker_array_bytes(t_ns: int, frame_id: str, markers) -> bytes:
    """visualization_msgs/MarkerArray from nodes/markers.py's plain tuples
    (ns, id, type, position, orientation, scale, colour, points (k, 3));
    action ADD, every other field empty/zero.  Equal byte for byte to the
    generic encoder (tests/test_markers.py)."""
    w = _Writer()
    w.u32(len(markers))
    for ns, mid, mtype, pos, quat, scale, colour, points in markers:
        w.header(t_ns, frame_id)
        w.string(ns)
        w.align(4)
        w.buf += struct.pack("<iii", int(mid), int(mtype), 0)
        w.f64s([float(v) for v in (*pos, *quat, *scale)], count=False)
        w.align(4)
        w.buf += struct.pack("<4f", *(float(c) for c in colour))
        w.buf += struct.pack("<iI", 0, 0)              # lifetime
        w.buf += b"\0"                                 # frame_locked
        pts = np.ascontiguousarray(points, dtype="<f8").reshape(-1)     # (the bytes of every point at once)
        w.u32(len(pts) // 3)
        if len(pts):
            w.align(8)
            w.buf += pts.tobytes()
        w.u32(0)                                       # colors
        w.string("")                                   # texture_resource
        w.header(0, "")                                # texture: header, format, data
        w.string("")
        w.u32(0)
        w.u32(0)                                       # uv_coordinates
        w.string("")                                   # text
        w.string("")                                   # mesh_resource
        w.string("")                                   # mesh_file: filename, data
        w.u32(0)
        w.buf += b"\0"                                 # mesh_use_embedded_materials
    return w.bytes()
