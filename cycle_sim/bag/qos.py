"""Offered-QoS profiles in the form rosbag2 (Jazzy, metadata version 9) stores them.

rosbag2 keeps, per topic, the list of QoS profiles the publishers offered, so
that ``ros2 bag play`` can offer the same durability and reliability (a latched
topic must come back transient_local or late subscribers miss it).  It stores
the list twice, and readers compare the two:

- in ``metadata.yaml`` as a YAML *sequence* of mappings (version 9; versions
  <= 8 stored one YAML *string* with integer enums, and Jazzy's parser rejects a
  string there);
- in each MCAP channel's ``offered_qos_profiles`` user-data entry as a YAML
  *string* holding the same sequence.

Policy names are rmw's (``keep_last``, ``reliable``, ``transient_local``,
``automatic`` ...; ``unknown`` where rmw has none); durations are
``{sec, nsec}`` with ``{9223372036, 854775807}`` for "infinite"
(RMW_DURATION_INFINITE).  rosbags drops a topic whose two copies disagree, so
both are produced from the same :class:`QosProfile`.
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Dict, List, Mapping, Sequence, Union

import yaml

from cycle_sim.errors import BagError

__all__ = [
    "QosProfile",
    "DEFAULT_QOS",
    "LATCHED_QOS",
    "INFINITE_NS",
    "qos_list",
    "qos_list_to_yaml",
    "qos_list_from_yaml",
]

#: RMW_DURATION_INFINITE in nanoseconds (INT64_MAX).
INFINITE_NS = 9223372036854775807

_HISTORY = ("system_default", "keep_last", "keep_all", "unknown")
_RELIABILITY = ("system_default", "reliable", "best_effort", "unknown", "best_available")
_DURABILITY = ("system_default", "transient_local", "volatile", "unknown", "best_available")
# rmw's enum has the deprecated manual_by_node at 2.
_LIVELINESS = ("system_default", "automatic", "manual_by_node", "manual_by_topic", "unknown",
               "best_available")


def _time_dict(ns: int) -> Dict[str, int]:
    return {"sec": int(ns // 1_000_000_000), "nsec": int(ns % 1_000_000_000)}


def _time_ns(value: Any, key: str) -> int:
    if isinstance(value, Mapping):
        try:
            return int(value["sec"]) * 1_000_000_000 + int(value["nsec"])
        except (KeyError, TypeError, ValueError):
            pass
    raise BagError(f"offered_qos_profiles: {key} must be {{sec, nsec}}, got {value!r}")


def _policy(value: Any, names: Sequence[str], key: str) -> str:
    """Accept an rmw name, an rclpy enum or an integer (metadata version <= 8)."""
    if hasattr(value, "name") and not isinstance(value, str):  # rclpy IntEnum
        value = value.name
    if isinstance(value, bool):
        raise BagError(f"offered_qos_profiles: {key} {value!r} is not a policy")
    if isinstance(value, int):
        if 0 <= value < len(names):
            return names[value]
        raise BagError(f"offered_qos_profiles: {key} {value} is out of range")
    text = str(value).strip().lower()
    if text in names:
        return text
    raise BagError(f"offered_qos_profiles: {key} {value!r} is not one of {', '.join(names)}")


@dataclass(frozen=True)
class QosProfile:
    """One offered QoS profile; defaults are a ROS 2 default publisher (reliable, volatile)."""

    history: str = "keep_last"
    depth: int = 10
    reliability: str = "reliable"
    durability: str = "volatile"
    deadline_ns: int = INFINITE_NS
    lifespan_ns: int = INFINITE_NS
    liveliness: str = "automatic"
    liveliness_lease_duration_ns: int = INFINITE_NS
    avoid_ros_namespace_conventions: bool = False

    def __post_init__(self) -> None:
        object.__setattr__(self, "history", _policy(self.history, _HISTORY, "history"))
        object.__setattr__(self, "reliability",
                           _policy(self.reliability, _RELIABILITY, "reliability"))
        object.__setattr__(self, "durability", _policy(self.durability, _DURABILITY, "durability"))
        object.__setattr__(self, "liveliness", _policy(self.liveliness, _LIVELINESS, "liveliness"))

    @property
    def latched(self) -> bool:
        """True when late subscribers get the last message (transient_local)."""
        return self.durability == "transient_local"

    def to_dict(self) -> Dict[str, Any]:
        """Version-9 mapping, keys in the order rosbag2 writes them."""
        return {
            "history": self.history,
            "depth": int(self.depth),
            "reliability": self.reliability,
            "durability": self.durability,
            "deadline": _time_dict(self.deadline_ns),
            "lifespan": _time_dict(self.lifespan_ns),
            "liveliness": self.liveliness,
            "liveliness_lease_duration": _time_dict(self.liveliness_lease_duration_ns),
            "avoid_ros_namespace_conventions": bool(self.avoid_ros_namespace_conventions),
        }

    @classmethod
    def from_dict(cls, item: Mapping[str, Any]) -> "QosProfile":
        """Parse a v9 (names) or v<=8 (integers) mapping; BagError names the bad key."""
        if not isinstance(item, Mapping):
            raise BagError(f"offered_qos_profiles: expected a mapping, got {item!r}")
        try:
            return cls(
                history=item.get("history", "keep_last"),
                depth=int(item.get("depth", 0)),
                reliability=item.get("reliability", "reliable"),
                durability=item.get("durability", "volatile"),
                deadline_ns=_time_ns(item["deadline"], "deadline") if "deadline" in item
                else INFINITE_NS,
                lifespan_ns=_time_ns(item["lifespan"], "lifespan") if "lifespan" in item
                else INFINITE_NS,
                liveliness=item.get("liveliness", "automatic"),
                liveliness_lease_duration_ns=_time_ns(
                    item["liveliness_lease_duration"], "liveliness_lease_duration")
                if "liveliness_lease_duration" in item else INFINITE_NS,
                avoid_ros_namespace_conventions=bool(
                    item.get("avoid_ros_namespace_conventions", False)),
            )
        except BagError:
            raise
        except (TypeError, ValueError) as err:
            raise BagError(f"offered_qos_profiles: {err}") from None

    @classmethod
    def from_rclpy(cls, profile: Any) -> "QosProfile":
        """Convert an ``rclpy.qos.QoSProfile`` (e.g. from ``get_publishers_info_by_topic``)."""
        def ns(duration: Any) -> int:
            value = getattr(duration, "nanoseconds", None)
            if value is None:
                return INFINITE_NS
            value = int(value)
            # rclpy reports "infinite"/"unspecified" as 0 or INT64_MAX; both mean no limit.
            return INFINITE_NS if value <= 0 or value >= INFINITE_NS else value

        return cls(
            history=profile.history,
            depth=int(profile.depth),
            reliability=profile.reliability,
            durability=profile.durability,
            deadline_ns=ns(profile.deadline),
            lifespan_ns=ns(profile.lifespan),
            liveliness=profile.liveliness,
            liveliness_lease_duration_ns=ns(profile.liveliness_lease_duration),
            avoid_ros_namespace_conventions=bool(profile.avoid_ros_namespace_conventions),
        )


DEFAULT_QOS = QosProfile()
#: What a latched publisher (``/cycle/model``, ``*_names``) offers.
LATCHED_QOS = QosProfile(depth=1, durability="transient_local")

QosLike = Union[None, str, QosProfile, Mapping[str, Any], Any]


def _one(value: Any) -> QosProfile:
    if isinstance(value, QosProfile):
        return value
    if isinstance(value, str):
        key = value.strip().lower()
        if key in ("latched", "transient_local"):
            return LATCHED_QOS
        if key in ("default", "reliable", "volatile"):
            return DEFAULT_QOS
        if key == "best_effort":
            return QosProfile(reliability="best_effort")
        raise BagError(
            f"qos {value!r}: expected 'default', 'latched', 'best_effort', a QosProfile or a mapping"
        )
    if isinstance(value, Mapping):
        return QosProfile.from_dict(value)
    if hasattr(value, "durability") and hasattr(value, "reliability"):
        return QosProfile.from_rclpy(value)
    raise BagError(f"qos {value!r}: not a QoS profile")


def qos_list(qos: Union[QosLike, Sequence[QosLike]]) -> List[QosProfile]:
    """Normalise what ``add_topic(qos=...)`` accepts into a list of profiles.

    None -> one default profile (what a plain ``create_publisher(..., 10)`` offers);
    'latched' -> one transient_local profile; a list -> one profile per publisher.
    """
    if qos is None:
        return [DEFAULT_QOS]
    if isinstance(qos, (list, tuple)):
        return [_one(q) for q in qos]
    return [_one(qos)]


def qos_list_to_yaml(profiles: Sequence[QosProfile]) -> str:
    """The MCAP channel user-data string (rosbag2: ``YAML::Dump`` of the sequence)."""
    if not profiles:
        return ""
    return yaml.safe_dump([p.to_dict() for p in profiles], default_flow_style=False,
                          sort_keys=False).strip()


def qos_list_from_yaml(value: Union[str, Sequence[Any], None]) -> List[QosProfile]:
    """Parse either stored form (v9 sequence, or a YAML string as in MCAP / v<=8 metadata)."""
    if value is None or value == "":
        return []
    if isinstance(value, str):
        try:
            value = yaml.safe_load(value)
        except yaml.YAMLError as err:
            raise BagError(f"offered_qos_profiles: not YAML ({str(err).splitlines()[0]})") from None
        if value is None:
            return []
    if not isinstance(value, (list, tuple)):
        raise BagError(f"offered_qos_profiles: expected a list, got {type(value).__name__}")
    return [QosProfile.from_dict(item) for item in value]

