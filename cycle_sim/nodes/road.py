"""``road`` node: the road surface under each wheel (a thin adapter over
:mod:`cycle_sim.world.road`).

Subscribes ``/cycle/contact_points`` (geometry_msgs/PoseArray: one pose per
wheel, in the order of the machine's wheels, frame ``odom``, REP-103) and
answers every message with ``/road/contact_surface`` (PoseArray, the SAME
header stamp): position = the contact's x, y with z = the road height (m,
up), orientation = the rotation taking +z to the road's unit normal.  In
lockstep the dynamics node waits for this answer.

Parameters (all changeable at run time; a change is validated as a whole and
refused with the reason if the result is not a valid road): ``type`` (flat,
incline, sine, bump, step, iso8608, csv), ``coordinate`` (path | x),
``start``, ``amplitude``, ``wavelength``, ``height``, ``length``, ``angle``,
``iso_class``, ``seed``, ``n_min``, ``n_max``, ``waves``, ``fade_in``,
``file`` (see cycle_sim/world/road.py for their meaning and units).
"""
from __future__ import annotations

import sys
from typing import Any, Dict, List, Optional

from geometry_msgs.msg import PoseArray
from rcl_interfaces.msg import SetParametersResult
from rclpy.node import Node

from cycle_sim.errors import CycleSimError
from cycle_sim.nodes import cdr
from cycle_sim.run import frames
from cycle_sim.nodes.common import STREAM_QOS, coerce, declare_all, run_node_main, spin_until_stopped
from cycle_sim.world.road import ROAD_DEFAULTS, RoadSurface, make_profile, road_spec

#: Parameter descriptions (ros2 param describe); see cycle_sim/world/road.py.
DOCS = {"type": "flat, incline, sine, bump, step, iso8608 or csv",
        "coordinate": "path (distance travelled) or x (world x)", "start": "where the feature begins [m]",
        "amplitude": "sine peak [m]", "wavelength": "sine wavelength [m]", "height": "bump / step height [m]",
        "length": "bump length / step ramp length [m]", "angle": "incline angle [rad]",
        "iso_class": "ISO 8608 class A-H", "seed": "ISO 8608 random seed", "n_min": "ISO 8608 band start [cycle/m]",
        "n_max": "ISO 8608 band end [cycle/m]", "waves": "ISO 8608 number of waves",
        "fade_in": "ISO 8608 fade-in length [m]", "file": "csv road file (s or x, height)"}
# relative: ``__ns:=/bike1`` moves the node with its machine's graph
CONTACTS_TOPIC = "cycle/contact_points"
SURFACE_TOPIC = "road/contact_surface"


class RoadNode(Node):
    def __init__(self, node_name: str = "road", **kwargs: Any) -> None:
        super().__init__(node_name, **kwargs)
        self.spec = declare_all(self, ROAD_DEFAULTS, docs=DOCS)
        self.spec = road_spec(self.spec)
        self.surface = RoadSurface(make_profile(self.spec), self.spec["coordinate"])
        self.answered = 0
        self._pub = self.create_publisher(PoseArray, SURFACE_TOPIC, STREAM_QOS)
        # raw: decoded by cdr.py (rclpy's message conversion is the slow part at 1 kHz)
        self._sub = self.create_subscription(PoseArray, CONTACTS_TOPIC, self._on_contacts, STREAM_QOS, raw=True)
        self.add_on_set_parameters_callback(self._on_set_parameters)
        self.get_logger().info(f"road: {self.describe()}")

    def describe(self) -> str:
        s = self.spec
        keys = {"sine": ("amplitude", "wavelength", "start"), "bump": ("height", "length", "start"),
                "step": ("height", "length", "start"), "incline": ("angle", "start"),
                "iso8608": ("iso_class", "seed", "start"), "csv": ("file",)}.get(s["type"], ())
        return s["type"] + "".join(f" {k}={s[k]}" for k in keys) + f" (coordinate {s['coordinate']})"

    def _on_set_parameters(self, params: List[Any]) -> SetParametersResult:
        candidate = dict(self.spec)
        try:
            for p in params:
                if p.name in ROAD_DEFAULTS:
                    candidate[p.name] = coerce(p.value, ROAD_DEFAULTS[p.name], p.name)
            candidate = road_spec(candidate)
            profile = make_profile(candidate)
        except CycleSimError as err:
            return SetParametersResult(successful=False, reason=str(err))
        self.spec = candidate
        if candidate["coordinate"] != self.surface.coordinate:
            self.surface = RoadSurface(profile, candidate["coordinate"])
        else:
            self.surface.profile = profile          # keep the distance travelled
        self.get_logger().info(f"road changed: {self.describe()}")
        return SetParametersResult(successful=True)

    def _on_contacts(self, data: bytes) -> None:
        try:
            t_ns, frame_id, p = cdr.decode_pose_array(data)
        except cdr.CdrError as err:
            self.get_logger().error(f"{CONTACTS_TOPIC}: {err}; ignored")
            return
        rows = p.tolist()
        heights, normals = self.surface.query_lists([r[:3] for r in rows], [frames.heading(r[3:]) for r in rows],
                                                    t_ns)
        poses = [((r[0], r[1], h), frames.quaternion_z_to(n)) for r, h, n in zip(rows, heights, normals)]
        # serialized deterministically (nodes/cdr.py); the same stamp as the request
        self._pub.publish(cdr.pose_array_bytes(t_ns, frame_id, poses))
        self.answered += 1

    def summary(self) -> Dict[str, Any]:
        return {"answered": self.answered, "road": self.describe()}


def main(args: Optional[List[str]] = None) -> int:
    """Console entry ``road_node``."""
    return run_node_main("road", RoadNode, spin_until_stopped, args)


if __name__ == "__main__":
    sys.exit(main())
