"""Standard ROS 2 topics of any MCAP bag as numpy time series, no model needed.

``read_topic(bag, topic)`` reads one topic of a rosbag2 directory or a bare
``.mcap`` file (mcap + mcap-ros2-support, no ROS install) into a
``TopicSeries``: times and one array per field.

    from cycle_analysis.bag import read_topic
    odom = read_topic("other_robot_bag", "/odom")
    odom.t, odom["twist.linear.x"], odom["yaw"]       # s, m/s, rad
    js = read_topic("other_robot_bag", "/joint_states")
    js["position.steer"]                             # one array per joint and quantity

Field names by type (frames and signs as recorded: nothing is converted):

- ``nav_msgs/msg/Odometry``: ``position.x/y/z``, ``orientation.x/y/z/w``,
  ``roll``, ``pitch``, ``yaw`` (from the quaternion, ZYX), ``twist.linear.x/y/z``,
  ``twist.angular.x/y/z``;
- ``sensor_msgs/msg/Imu``: ``orientation.*``, ``roll``/``pitch``/``yaw``,
  ``angular_velocity.x/y/z``, ``linear_acceleration.x/y/z``;
- ``sensor_msgs/msg/JointState``: ``position.NAME``, ``velocity.NAME``,
  ``effort.NAME`` per joint (a joint missing from a message is NaN there);
- ``geometry_msgs/msg/TwistStamped`` / ``Twist``: ``linear.x/y/z``, ``angular.x/y/z``;
- ``std_msgs/msg/Float64MultiArray`` (and the other ``*MultiArray``):
  ``data`` as an (n, width) array, NaN-padded when lengths vary;
- any other type: every numeric field, nested names joined by dots
  (``header.stamp`` becomes the time, not a field), fixed-length numeric
  arrays as ``name[i]``; strings and variable-length arrays of messages are
  left out.

Time ``t``: the message's ``header.stamp`` when it has one (s), else the
log time; ``log_time`` is always the log time (s).
"""
from __future__ import annotations

import warnings
from dataclasses import dataclass, field

import numpy as np

from cycle_sim.errors import BagError

NUMERIC = (int, float, bool, np.integer, np.floating)


@dataclass
class TopicSeries:
    topic: str
    type: str
    t: np.ndarray                       # s: header stamp where present, else log time
    log_time: np.ndarray                # s
    fields: dict = field(default_factory=dict)     # name -> (n,) or (n, width) array
    frame_id: str | None = None
    names: list = field(default_factory=list)      # joint names (JointState)

    def __getitem__(self, name):
        try:
            return self.fields[name]
        except KeyError:
            raise KeyError(f"{self.topic} ({self.type}) has no field {name!r}; fields: {', '.join(self.fields)}") from None

    def __len__(self):
        return len(self.t)

    def as_dict(self):
        return {"topic": self.topic, "type": self.type, "t": self.t.tolist(), "frame_id": self.frame_id,
                "fields": {k: np.asarray(v).tolist() for k, v in self.fields.items()}}


def _stamp(msg):
    h = getattr(msg, "header", None)
    st = getattr(h, "stamp", None)
    if st is None or not hasattr(st, "sec"):
        return None
    return float(st.sec) + 1e-9 * float(st.nanosec)


def _quat_rpy(qx, qy, qz, qw):
    """Roll, pitch, yaw (rad; ZYX Tait-Bryan) of unit quaternions."""
    roll = np.arctan2(2 * (qw * qx + qy * qz), 1 - 2 * (qx * qx + qy * qy))
    pitch = np.arcsin(np.clip(2 * (qw * qy - qz * qx), -1.0, 1.0))
    yaw = np.arctan2(2 * (qw * qz + qx * qy), 1 - 2 * (qy * qy + qz * qz))
    return roll, pitch, yaw


def _flatten(obj, prefix, out):
    """Numeric leaves of a decoded message into ``out`` (name -> value)."""
    for name in getattr(obj, "__slots__", ()):
        if name.startswith("_"):
            continue
        value = getattr(obj, name)
        key = f"{prefix}{name}"
        if key == "header" or (prefix == "" and name == "header"):
            continue
        if isinstance(value, NUMERIC):
            out[key] = float(value)
        elif isinstance(value, (list, tuple, np.ndarray, bytes)):
            vals = list(value)
            if vals and all(isinstance(v, NUMERIC) for v in vals):
                for i, v in enumerate(vals):
                    out[f"{key}[{i}]"] = float(v)
        elif hasattr(value, "__slots__"):
            if hasattr(value, "sec") and hasattr(value, "nanosec"):      # a time or duration
                out[key] = float(value.sec) + 1e-9 * float(value.nanosec)
            else:
                _flatten(value, key + ".", out)


def _rows_to_fields(rows):
    names = []
    seen = set()
    for r in rows:
        for k in r:
            if k not in seen:
                seen.add(k)
                names.append(k)
    return {k: np.array([r.get(k, np.nan) for r in rows], float) for k in names}


def _joint_state(msgs):
    names = []
    for m in msgs:
        for nm in m.name:
            if nm not in names:
                names.append(nm)
    fields = {}
    for quantity in ("position", "velocity", "effort"):
        for j, nm in enumerate(names):
            col = np.full(len(msgs), np.nan)
            for i, m in enumerate(msgs):
                vals = list(getattr(m, quantity))
                if nm in m.name:
                    k = list(m.name).index(nm)
                    if k < len(vals):
                        col[i] = float(vals[k])
            if np.any(np.isfinite(col)):
                fields[f"{quantity}.{nm}"] = col
    return fields, names


def _multiarray(msgs):
    width = max((len(m.data) for m in msgs), default=0)
    data = np.full((len(msgs), width), np.nan)
    for i, m in enumerate(msgs):
        vals = np.asarray(list(m.data), float)
        data[i, :len(vals)] = vals
    return {"data": data}


def _pose_fields(rows, prefix=""):
    q = [rows[f"{prefix}orientation.{c}"] for c in "xyzw"]
    roll, pitch, yaw = _quat_rpy(*q)
    return {"roll": roll, "pitch": pitch, "yaw": yaw}


def _decode(type_name, msgs):
    """(fields, names) of a list of decoded messages of one type."""
    short = type_name.replace("/msg/", "/")
    if short == "sensor_msgs/JointState":
        return _joint_state(msgs)
    if short.startswith("std_msgs/") and short.endswith("MultiArray"):
        return _multiarray(msgs), []
    rows = []
    for m in msgs:
        r = {}
        _flatten(m, "", r)
        rows.append(r)
    fields = _rows_to_fields(rows)
    if short == "nav_msgs/Odometry":
        fields = {k.replace("pose.pose.", "").replace("twist.twist.", "twist."): v for k, v in fields.items()
                  if "covariance" not in k}
        fields.update(_pose_fields(fields))
    elif short == "sensor_msgs/Imu":
        fields = {k: v for k, v in fields.items() if "covariance" not in k}
        fields.update(_pose_fields(fields))
    elif short in ("geometry_msgs/TwistStamped", "geometry_msgs/AccelStamped", "geometry_msgs/WrenchStamped"):
        fields = {k.split(".", 1)[1] if k.count(".") == 2 else k: v for k, v in fields.items()}
    elif short == "geometry_msgs/PoseStamped":
        fields = {k.replace("pose.", "", 1): v for k, v in fields.items()}
        fields.update(_pose_fields(fields))
    return fields, []


def _open(bag):
    from cycle_sim.bag.reader import BagReader
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        reader = BagReader(str(bag))
        topics = reader.topics()
    return reader, topics


def read_topic(bag, topic):
    """One topic of a bag as a ``TopicSeries`` (module docstring); BagError
    (one line) when the bag has no such topic or its messages cannot be read."""
    reader, topics = _open(bag)
    if topic not in topics:
        raise BagError(f"{bag}: no topic {topic}; topics: {', '.join(sorted(topics)) or 'none'}")
    type_name = topics[topic][0]
    msgs, log = [], []
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        for _, lt, msg in reader.messages([topic]):
            msgs.append(msg)
            log.append(lt * 1e-9)
    log = np.array(log, float)
    stamps = [_stamp(m) for m in msgs]
    t = np.array(stamps, float) if msgs and all(s is not None for s in stamps) else log.copy()
    try:
        fields, names = _decode(type_name, msgs)
    except (AttributeError, TypeError, ValueError) as err:
        raise BagError(f"{bag}: {topic} ({type_name}) cannot be read as a time series: {err}") from None
    frame = getattr(getattr(msgs[0], "header", None), "frame_id", None) if msgs else None
    return TopicSeries(topic, type_name, t, log, fields, frame, names)


def describe(bag):
    """Every topic with its type, count and what ``read_topic`` gives for it
    (field names, or why not), reading one message of each."""
    reader, topics = _open(bag)
    out = {}
    first = {}
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        try:
            for topic, _, msg in reader.messages():
                first.setdefault(topic, msg)
                if len(first) == len(topics):
                    break
        except BagError as err:
            first.setdefault("__error__", str(err))
    for topic, (type_name, count) in sorted(topics.items()):
        entry = {"type": type_name, "count": count}
        msg = first.get(topic)
        if msg is None:
            entry["readable"] = False
            entry["reason"] = first.get("__error__", "no message could be decoded")
        else:
            try:
                fields, _ = _decode(type_name, [msg])
            except (AttributeError, TypeError, ValueError) as err:
                fields, entry["reason"] = {}, str(err)
            entry["readable"] = bool(fields)
            entry["fields"] = list(fields)
            if not fields:
                entry.setdefault("reason", "no numeric fields")
        out[topic] = entry
    return {"path": str(bag), "topics": out, "metadata": reader.metadata is not None}
