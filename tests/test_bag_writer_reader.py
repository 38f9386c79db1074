"""Bag layer without ROS: BagWriter -> BagReader and the independent rosbags reader.

Real files, real parsers, no mocks.  A bag that this project writes must be
read identically by our reader (mcap + mcap-ros2-support) and by rosbags,
which also checks that metadata.yaml and the MCAP agree (rosbags silently
drops a topic whose QoS differs between the two).
"""
from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest
import yaml
from mcap.reader import NonSeekingReader, SeekingReader
from mcap.writer import Writer as McapWriter

from cycle_sim.bag import (BagReader, BagWarning, BagWriter, LATCHED_QOS, QosProfile,
                           recover_bag)
from cycle_sim.bag.msgdefs import message_definition, msg_file, type_description_hash
from cycle_sim.bag.qos import qos_list_from_yaml
from cycle_sim.errors import BagError

T0 = 1_700_000_000_000_000_000
N = 200


def _state(i: int) -> dict:
    return {"layout": {"dim": [{"label": "x", "size": 2, "stride": 2}], "data_offset": 0},
            "data": [float(i), -0.5 * i]}


def _joints(i: int) -> dict:
    return {"header": {"stamp": {"sec": i, "nanosec": 7}, "frame_id": "base"},
            "name": ["steer", "rear_wheel"], "position": [0.01 * i, 1.0], "velocity": [0.0, 2.0],
            "effort": []}


def _odom(i: int) -> dict:
    vec = {"x": 0.0, "y": 0.0, "z": 0.0}
    return {"header": {"stamp": {"sec": i, "nanosec": 0}, "frame_id": "odom"},
            "child_frame_id": "base_link",
            "pose": {"pose": {"position": {"x": float(i), "y": 2.0, "z": 0.5},
                              "orientation": {"x": 0.0, "y": 0.0, "z": 0.0, "w": 1.0}},
                     "covariance": [0.1] * 36},
            "twist": {"twist": {"linear": {"x": 5.0, "y": 0.0, "z": 0.0}, "angular": vec},
                      "covariance": [0.0] * 36}}


def write_sample(directory: Path, **kwargs) -> Path:
    with BagWriter(directory, **kwargs) as w:
        w.add_topic("/cycle/state_names", "std_msgs/msg/String", qos="latched")
        w.add_topic("/cycle/state", "std_msgs/msg/Float64MultiArray")
        w.add_topic("/cycle/joint_states", "sensor_msgs/msg/JointState")
        w.add_topic("/cycle/odom", "nav_msgs/msg/Odometry", qos=QosProfile(depth=5))
        w.write_message("/cycle/state_names", {"data": "x y phi"}, T0)
        for i in range(N):
            t = T0 + (i + 1) * 1_000_000
            w.write_message("/cycle/state", _state(i), t)
            w.write_message("/cycle/joint_states", _joints(i), t + 1)
            if i % 10 == 0:
                w.write_message("/cycle/odom", _odom(i), t + 2)
    return directory


EXPECTED = {"/cycle/state_names": 1, "/cycle/state": N, "/cycle/joint_states": N,
            "/cycle/odom": N // 10}


# --------------------------------------------------------------------------- round trip
def test_round_trip_project_reader(tmp_path):
    bag = write_sample(tmp_path / "run")
    reader = BagReader(bag)
    assert {t: c for t, (_, c) in reader.topics().items()} == EXPECTED
    assert reader.topics()["/cycle/odom"][0] == "nav_msgs/msg/Odometry"
    assert reader.complete and reader.problems == []
    assert reader.latched("/cycle/state_names") and not reader.latched("/cycle/state")

    seen = {t: [] for t in EXPECTED}
    for topic, t_ns, msg in reader.messages():
        seen[topic].append((t_ns, msg))
    assert seen["/cycle/state_names"][0][1].data == "x y phi"
    states = [m for _, m in seen["/cycle/state"]]
    assert [list(m.data) for m in states] == [[float(i), -0.5 * i] for i in range(N)]
    assert states[3].layout.dim[0].label == "x"
    js = seen["/cycle/joint_states"][17][1]
    assert js.name == ["steer", "rear_wheel"] and js.header.stamp.sec == 17
    assert js.position == pytest.approx([0.17, 1.0])
    odom_t, odom = seen["/cycle/odom"][2]
    assert odom_t == T0 + 21 * 1_000_000 + 2
    assert odom.pose.pose.position.x == 20.0 and odom.child_frame_id == "base_link"
    assert list(odom.pose.covariance) == [0.1] * 36
    # topic filter
    assert sum(1 for _ in reader.messages(["/cycle/odom"])) == N // 10


def test_round_trip_rosbags_reader(tmp_path):
    rosbags = pytest.importorskip("rosbags.rosbag2")
    from rosbags.interfaces import QosDurability
    from rosbags.typesys import Stores, get_typestore

    bag = write_sample(tmp_path / "run")
    store = get_typestore(Stores.ROS2_JAZZY)
    with rosbags.Reader(bag) as reader:
        conns = {c.topic: c for c in reader.connections}
        # every topic must come back (rosbags drops one whose metadata and MCAP QoS differ)
        assert set(conns) == set(EXPECTED)
        assert {t: c.msgcount for t, c in conns.items()} == EXPECTED
        assert conns["/cycle/state_names"].ext.offered_qos_profiles[0].durability \
            == QosDurability.TRANSIENT_LOCAL
        assert conns["/cycle/odom"].ext.offered_qos_profiles[0].depth == 5
        assert conns["/cycle/state"].digest.startswith("RIHS01_")
        counts = {t: 0 for t in EXPECTED}
        states = []
        for conn, t_ns, raw in reader.messages():
            msg = store.deserialize_cdr(raw, conn.msgtype)
            counts[conn.topic] += 1
            if conn.topic == "/cycle/state":
                states.append(list(msg.data))
            if conn.topic == "/cycle/state_names":
                assert msg.data == "x y phi" and t_ns == T0
            if conn.topic == "/cycle/joint_states" and counts[conn.topic] == 5:
                assert list(msg.name) == ["steer", "rear_wheel"] and msg.header.stamp.sec == 4
        assert counts == EXPECTED
        assert states == [[float(i), -0.5 * i] for i in range(N)]
        assert reader.message_count == sum(EXPECTED.values())


def test_metadata_matches_mcap(tmp_path):
    bag = write_sample(tmp_path / "run")
    meta = yaml.safe_load((bag / "metadata.yaml").read_text())["rosbag2_bagfile_information"]
    assert meta["version"] == 9 and meta["storage_identifier"] == "mcap"
    assert meta["ros_distro"] == "jazzy"
    assert meta["relative_file_paths"] == ["run_0.mcap"]
    assert meta["message_count"] == sum(EXPECTED.values())
    assert meta["starting_time"]["nanoseconds_since_epoch"] == T0
    assert meta["duration"]["nanoseconds"] == N * 1_000_000 + 1
    assert meta["files"][0]["message_count"] == sum(EXPECTED.values())
    by_name = {e["topic_metadata"]["name"]: e for e in meta["topics_with_message_count"]}
    assert {k: v["message_count"] for k, v in by_name.items()} == EXPECTED

    with (bag / "run_0.mcap").open("rb") as f:
        reader = SeekingReader(f)
        header = reader.get_header()
        summary = reader.get_summary()
    assert header.profile == "ros2"
    assert {s.encoding for s in summary.schemas.values()} == {"ros2msg"}
    for channel in summary.channels.values():
        tm = by_name[channel.topic]["topic_metadata"]
        assert channel.message_encoding == "cdr" == tm["serialization_format"]
        assert summary.schemas[channel.schema_id].name == tm["type"]
        # metadata.yaml keeps a YAML sequence, the channel a YAML string: same profiles
        assert isinstance(tm["offered_qos_profiles"], list)
        assert isinstance(channel.metadata["offered_qos_profiles"], str)
        assert qos_list_from_yaml(channel.metadata["offered_qos_profiles"]) \
            == qos_list_from_yaml(tm["offered_qos_profiles"])
        assert channel.metadata["topic_type_hash"] == tm["type_description_hash"]
        assert summary.statistics.channel_message_counts[channel.id] == EXPECTED[channel.topic]
    latched = by_name["/cycle/state_names"]["topic_metadata"]["offered_qos_profiles"][0]
    assert latched["durability"] == "transient_local" and latched["reliability"] == "reliable"
    assert latched["deadline"] == {"sec": 9223372036, "nsec": 854775807}


def test_metadata_exists_from_open_and_is_refreshed(tmp_path):
    bag = tmp_path / "live"
    w = BagWriter(bag, flush_interval_s=0.05)
    meta = yaml.safe_load((bag / "metadata.yaml").read_text())["rosbag2_bagfile_information"]
    assert meta["message_count"] == 0 and meta["relative_file_paths"] == ["live_0.mcap"]
    w.add_topic("/a", "std_msgs/msg/Float64MultiArray")
    for i in range(20):
        w.write_message("/a", _state(i), T0 + i)
    time.sleep(0.06)
    w.write_message("/a", _state(20), T0 + 20)  # a write after the interval flushes
    meta = yaml.safe_load((bag / "metadata.yaml").read_text())["rosbag2_bagfile_information"]
    assert meta["message_count"] == 21
    # what metadata.yaml counts is already on disk, before close()
    with pytest.warns(BagWarning):
        assert BagReader(bag).topics()["/a"][1] == 21
    w.close()
    assert BagReader(bag).topics()["/a"][1] == 21


def test_compression_zstd_readable_by_both(tmp_path):
    rosbags = pytest.importorskip("rosbags.rosbag2")
    bag = write_sample(tmp_path / "z", compression="zstd")
    assert BagReader(bag).message_count == sum(EXPECTED.values())
    with rosbags.Reader(bag) as reader:
        assert reader.message_count == sum(EXPECTED.values())


# --------------------------------------------------------------------------- splitting
def test_split_by_size(tmp_path):
    rosbags = pytest.importorskip("rosbags.rosbag2")
    # ~90 kB of messages; each file also repeats the schemas (~7 kB)
    bag = write_sample(tmp_path / "split", chunk_size=2048, max_bytes=25000)
    files = sorted(p.name for p in bag.glob("*.mcap"))
    assert len(files) >= 3
    meta = yaml.safe_load((bag / "metadata.yaml").read_text())["rosbag2_bagfile_information"]
    assert meta["relative_file_paths"] == [f"split_{i}.mcap" for i in range(len(files))]
    assert [f["path"] for f in meta["files"]] == meta["relative_file_paths"]
    assert sum(f["message_count"] for f in meta["files"]) == sum(EXPECTED.values())
    for name in files:  # each split file is a complete MCAP on its own
        with (bag / name).open("rb") as f:
            assert SeekingReader(f).get_summary() is not None
    reader = BagReader(bag)
    assert {t: c for t, (_, c) in reader.topics().items()} == EXPECTED
    values = [m.data[0] for t, _, m in reader.messages(["/cycle/state"])]
    assert values == [float(i) for i in range(N)]  # order kept across files
    with rosbags.Reader(bag) as rb:
        assert {c.topic: c.msgcount for c in rb.connections} == EXPECTED
        assert sum(1 for _ in rb.messages()) == sum(EXPECTED.values())


def test_split_by_duration(tmp_path):
    bag = write_sample(tmp_path / "dur", max_duration_s=0.05)  # 200 ms of data -> 4+ files
    meta = yaml.safe_load((bag / "metadata.yaml").read_text())["rosbag2_bagfile_information"]
    assert len(meta["relative_file_paths"]) >= 4
    for f in meta["files"]:
        assert f["duration"]["nanoseconds"] < 50_000_000
    assert BagReader(bag).message_count == sum(EXPECTED.values())


# --------------------------------------------------------------------------- crash safety
_KILLED_WRITER = r"""
import sys, time
from cycle_sim.bag import BagWriter
w = BagWriter(sys.argv[1], chunk_size=1024, flush_interval_s=0.05)
w.add_topic("/latched", "std_msgs/msg/String", qos="latched")
w.add_topic("/a", "std_msgs/msg/Float64MultiArray")
w.write_message("/latched", {"data": "model"}, 1)
i = 0
while True:
    w.write_message("/a", {"layout": {"dim": [], "data_offset": 0}, "data": [float(i)]}, 10 + i)
    i += 1
    if i == 500:
        print("half", flush=True)
    time.sleep(0.0002)
"""


def test_sigkilled_writer_leaves_readable_bag(tmp_path):
    bag = tmp_path / "killed"
    proc = subprocess.Popen([sys.executable, "-c", _KILLED_WRITER, str(bag)],
                            stdout=subprocess.PIPE, text=True)
    try:
        assert proc.stdout.readline().strip() == "half"
        time.sleep(0.3)
        proc.send_signal(signal.SIGKILL)
        proc.wait(timeout=10)
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait()
    mcap_file = bag / "killed_0.mcap"
    # the mcap library itself reads the cut file in stream mode up to the damage
    direct = []
    with mcap_file.open("rb") as f:
        try:
            for _, channel, message in NonSeekingReader(f).iter_messages(log_time_order=False):
                direct.append((channel.topic, message.log_time))
        except Exception:
            pass
    assert len(direct) > 500
    with pytest.warns(BagWarning, match="killed"):
        reader = BagReader(bag)
        got = [(t, ts, m) for t, ts, m in reader.messages()]
    assert [(t, ts) for t, ts, _ in got] == direct
    assert got[0][0] == "/latched" and got[0][2].data == "model"
    values = [m.data[0] for t, _, m in got if t == "/a"]
    assert values == [float(i) for i in range(len(values))]  # no gap before the cut
    assert reader.problems and "killed_0.mcap" in reader.problems[0]
    meta = yaml.safe_load((bag / "metadata.yaml").read_text())["rosbag2_bagfile_information"]
    assert 0 < meta["message_count"] <= len(got)  # never claims more than is on disk
    with pytest.raises(BagError, match="cut short"):
        list(BagReader(bag, strict=True).messages())

    # recover_bag: a complete copy that strict readers (rosbags) accept too
    with pytest.warns(BagWarning, match="recovered"):
        fixed = recover_bag(bag)
    assert fixed == tmp_path / "killed_recovered"
    again = BagReader(fixed, strict=True)
    assert [(t, ts) for t, ts, _ in again.messages()] == direct
    assert again.latched("/latched") and again.complete
    rosbags = pytest.importorskip("rosbags.rosbag2")
    with rosbags.Reader(fixed) as rb:
        assert sum(1 for _ in rb.messages()) == len(direct)
        assert {c.topic for c in rb.connections} == {"/latched", "/a"}


# --------------------------------------------------------------------------- message definitions
def test_message_definition_from_installed_msg_files():
    text = message_definition("nav_msgs/msg/Odometry")
    assert text.startswith("# This represents an estimate of a position")
    for dep in ("std_msgs/Header", "builtin_interfaces/Time", "geometry_msgs/PoseWithCovariance",
                "geometry_msgs/Vector3"):
        assert f"\n{'=' * 80}\nMSG: {dep}\n" in text
    assert text.count("MSG: geometry_msgs/Vector3") == 1  # each dependency once
    assert message_definition("std_msgs/Float64MultiArray") == \
        message_definition("std_msgs/msg/Float64MultiArray")
    assert msg_file("std_msgs/msg/String").name == "String.msg"
    assert type_description_hash("std_msgs/msg/String").startswith("RIHS01_")


def test_msgdefs_do_not_import_rclpy():
    code = ("import sys; from cycle_sim.bag import message_definition, BagReader, BagWriter;"
            "message_definition('sensor_msgs/msg/JointState');"
            "print(json.dumps(sorted(m for m in ('rclpy', 'std_msgs', 'sensor_msgs') "
            "if m in sys.modules)))")
    out = subprocess.run([sys.executable, "-c", "import json;" + code], capture_output=True,
                         text=True, check=True)
    assert json.loads(out.stdout) == []


def test_unknown_type_is_a_clear_error(tmp_path):
    with pytest.raises(BagError, match="no_such_msgs/msg/Thing"):
        message_definition("no_such_msgs/msg/Thing")
    with pytest.raises(BagError, match="package/msg/Type"):
        message_definition("not a type")
    with BagWriter(tmp_path / "b") as w:
        with pytest.raises(BagError, match="NoSuchType"):
            w.add_topic("/x", "std_msgs/msg/NoSuchType")


# --------------------------------------------------------------------------- refusals
def test_writer_refusals(tmp_path):
    bag = write_sample(tmp_path / "once")
    with pytest.raises(BagError, match="already holds a bag"):
        BagWriter(bag)
    with BagWriter(tmp_path / "w") as w:
        with pytest.raises(BagError, match="add_topic"):
            w.write("/nope", b"\x00\x01\x00\x00", 1)
        with pytest.raises(BagError, match="absolute"):
            w.add_topic("relative", "std_msgs/msg/String")
        w.add_topic("/s", "std_msgs/msg/String")
        with pytest.raises(BagError, match="already recorded as std_msgs/msg/String"):
            w.add_topic("/s", "std_msgs/msg/Float64")
        w.add_topic("/f", "std_msgs/msg/Float64")
        with pytest.raises(BagError, match="does not fit"):
            w.write_message("/f", {"data": "not a number"}, 1)
    with pytest.raises(BagError, match="closed"):
        w.write("/s", b"", 1)
    with pytest.raises(BagError, match="compression"):
        BagWriter(tmp_path / "c", compression="bz2")


def test_reader_missing_path(tmp_path):
    with pytest.raises(BagError, match=r"nowhere.*no such file"):
        BagReader(tmp_path / "nowhere")


def test_reader_empty_directory(tmp_path):
    (tmp_path / "empty").mkdir()
    with pytest.raises(BagError, match="no metadata.yaml and no .mcap files"):
        BagReader(tmp_path / "empty")


def test_reader_empty_file(tmp_path):
    (tmp_path / "zero.mcap").write_bytes(b"")
    with pytest.raises(BagError, match=r"zero.mcap: empty"):
        BagReader(tmp_path / "zero.mcap")


def test_reader_garbage_file(tmp_path):
    path = tmp_path / "noise.mcap"
    path.write_bytes(os.urandom(4096))
    with pytest.raises(BagError, match=r"noise.mcap: not an MCAP file"):
        BagReader(path)
    text = tmp_path / "bag.mcap"
    text.write_text(json.dumps({"not": "a bag"}))
    with pytest.raises(BagError, match="not an MCAP file"):
        BagReader(text)


def test_reader_foreign_profile(tmp_path):
    path = tmp_path / "ros1.mcap"
    with path.open("wb") as f:
        w = McapWriter(f)
        w.start(profile="ros1", library="test")
        sid = w.register_schema("std_msgs/String", "ros1msg", b"string data")
        cid = w.register_channel("/chatter", "ros1", sid)
        w.add_message(cid, log_time=1, publish_time=1, data=b"\x01\x00\x00\x00a")
        w.finish()
    with pytest.raises(BagError, match=r"ros1.mcap: MCAP profile is 'ros1', expected 'ros2'"):
        BagReader(path)


def test_reader_foreign_encoding(tmp_path):
    path = tmp_path / "json.mcap"
    with path.open("wb") as f:
        w = McapWriter(f)
        w.start(profile="ros2", library="test")
        sid = w.register_schema("x", "jsonschema", b"{}")
        cid = w.register_channel("/j", "json", sid)
        w.add_message(cid, log_time=1, publish_time=1, data=b"{}")
        w.finish()
    with pytest.raises(BagError, match=r"/j has message encoding 'json', expected 'cdr'"):
        BagReader(path).topics()


def test_reader_truncated_file(tmp_path):
    bag = write_sample(tmp_path / "cut", chunk_size=4096)
    mcap_file = bag / "cut_0.mcap"
    data = mcap_file.read_bytes()
    mcap_file.write_bytes(data[: len(data) // 2])  # cut through a chunk
    with pytest.warns(BagWarning, match="cut short"):
        reader = BagReader(bag)
        count = sum(1 for _ in reader.messages())
    assert 0 < count < sum(EXPECTED.values())
    assert reader.problems and str(mcap_file) in reader.problems[0]
    with pytest.raises(BagError, match=r"cut_0.mcap: cut short after \d+ complete messages"):
        list(BagReader(bag, strict=True).messages())


def test_reader_corrupt_chunk(tmp_path):
    bag = write_sample(tmp_path / "bad", chunk_size=4096)
    mcap_file = bag / "bad_0.mcap"
    data = bytearray(mcap_file.read_bytes())
    data[len(data) // 3] ^= 0xFF  # flip bits inside a chunk: CRC mismatch
    mcap_file.write_bytes(bytes(data))
    with pytest.raises(BagError, match="damaged"):
        list(BagReader(bag, strict=True).messages())


def test_reader_foreign_metadata(tmp_path):
    bag = tmp_path / "sqlite"
    bag.mkdir()
    (bag / "metadata.yaml").write_text(yaml.safe_dump({"rosbag2_bagfile_information": {
        "version": 5, "storage_identifier": "sqlite3", "relative_file_paths": ["sqlite_0.db3"]}}))
    with pytest.raises(BagError, match="storage_identifier is 'sqlite3'"):
        BagReader(bag)
    (bag / "metadata.yaml").write_text("key: [unclosed")
    with pytest.raises(BagError, match="not valid YAML"):
        BagReader(bag)
    (bag / "metadata.yaml").write_text("just: a mapping\n")
    with pytest.raises(BagError, match="no 'rosbag2_bagfile_information'"):
        BagReader(bag)


def test_reader_metadata_lists_missing_file(tmp_path):
    bag = write_sample(tmp_path / "gone")
    (bag / "gone_0.mcap").unlink()
    with pytest.raises(BagError, match="lists gone_0.mcap but that file is missing"):
        BagReader(bag)


def test_reader_accepts_single_file_and_no_metadata(tmp_path):
    bag = write_sample(tmp_path / "one")
    assert BagReader(bag / "one_0.mcap").message_count == sum(EXPECTED.values())
    (bag / "metadata.yaml").unlink()
    reader = BagReader(bag)
    assert reader.metadata is None
    assert {t: c for t, (_, c) in reader.topics().items()} == EXPECTED
    assert reader.latched("/cycle/state_names")  # QoS also comes from the MCAP channel


def test_qos_profile_parsing():
    assert LATCHED_QOS.latched
    legacy = QosProfile.from_dict({"history": 1, "depth": 1, "reliability": 1, "durability": 1,
                                   "deadline": {"sec": 0, "nsec": 0},
                                   "lifespan": {"sec": 0, "nsec": 0}, "liveliness": 1,
                                   "liveliness_lease_duration": {"sec": 0, "nsec": 0},
                                   "avoid_ros_namespace_conventions": False})
    assert legacy.durability == "transient_local" and legacy.history == "keep_last"
    with pytest.raises(BagError, match="durability 'sticky'"):
        QosProfile(durability="sticky")


def test_fast_message_path_writes_the_same_file_as_mcap():
    """BagWriter appends messages through writer._add_message (the recorder's hot
    path), not mcap's add_message: same bytes, chunk indexes and statistics,
    out-of-order log times and several chunks included."""
    import io
    import random

    from mcap.writer import Writer

    from cycle_sim.bag import writer as W

    def make(fast):
        f = io.BytesIO()
        w = Writer(f, chunk_size=2000)
        w.start("ros2", "test")
        sid = w.register_schema("s", "ros2msg", b"float64 x")
        chans = [w.register_channel(f"/t{k}", "cdr", sid) for k in range(3)]
        r = random.Random(1)
        for i in range(3000):
            ch = r.choice(chans)
            t = 1000 + 7 * i - r.randint(0, 20)
            data = bytes(r.randint(0, 255) for _ in range(r.randint(4, 60)))
            if fast:
                W._add_message(w, ch, t, t + 1, data, i)
            else:
                w.add_message(channel_id=ch, log_time=t, publish_time=t + 1, data=data, sequence=i)
        w.finish()
        return f.getvalue()

    from mcap.reader import make_reader

    fast = make(True)
    assert fast == make(False)
    summary = make_reader(io.BytesIO(fast)).get_summary()
    assert len(summary.chunk_indexes) > 10 and summary.statistics.message_count == 3000
