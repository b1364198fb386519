"""Bag writing and reading without ROS: layout, bytes, QoS, compression, bad input."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
import yaml
from mcap.reader import make_reader

from esc.bag import BagError, BagReader, BagWriter, bag_info
from esc.bag.io import to_bag_qos
from esc.bag.types import typestore
from esc.topics import topic

STORE = typestore()


def _string(text: str) -> bytes:
    msg = STORE.types["std_msgs/msg/String"](data=text)
    return bytes(STORE.serialize_cdr(msg, "std_msgs/msg/String"))


def _prior(goal: str) -> bytes:
    types = STORE.types
    header = types["std_msgs/msg/Header"](
        stamp=types["builtin_interfaces/msg/Time"](sec=1, nanosec=2), frame_id="")
    msg = types["esc_interfaces/msg/PriorTable"](
        header=header, goal=goal, kind="room", labels=["kitchen", "bathroom"],
        scores=np.array([0.1, 0.9], dtype=np.float32), backend="table", model="m",
        prompt_version="1")
    return bytes(STORE.serialize_cdr(msg, "esc_interfaces/msg/PriorTable"))


def _write(path: Path, compression: str = "none") -> list[tuple[str, int, bytes]]:
    sent = []
    with BagWriter(path, compression) as w:
        w.add_topic("/esc/goal", "std_msgs/msg/String", [to_bag_qos(topic("/esc/goal").publisher)])
        w.add_topic("/esc/prior", "esc_interfaces/msg/PriorTable")
        for i in range(20):
            for name, data in (("/esc/goal", _string(f"goal {i}")), ("/esc/prior", _prior("g"))):
                ts = 1_000_000_000 + i * 100_000_000
                w.write(name, ts, data)
                sent.append((name, ts, data))
    return sent


def test_layout_is_rosbag2_mcap(tmp_path: Path) -> None:
    bag = tmp_path / "run1"
    _write(bag)
    assert sorted(p.name for p in bag.iterdir()) == ["metadata.yaml", "run1.mcap"]
    meta = yaml.safe_load((bag / "metadata.yaml").read_text())["rosbag2_bagfile_information"]
    assert meta["storage_identifier"] == "mcap"
    assert meta["message_count"] == 40


def test_bytes_come_back_in_order(tmp_path: Path) -> None:
    bag = tmp_path / "b"
    sent = _write(bag)
    with BagReader(bag) as r:
        got = [(m.topic, m.timestamp_ns, m.data) for m in r.messages()]
        assert r.topics == {"/esc/goal": "std_msgs/msg/String",
                            "/esc/prior": "esc_interfaces/msg/PriorTable"}
        qos = r.offered_qos("/esc/goal")[0]
        assert qos.durability.name == "TRANSIENT_LOCAL" and qos.depth == 1
    assert got == sent


@pytest.mark.parametrize("compression", ["none", "zstd"])
def test_mcap_library_reads_it(tmp_path: Path, compression: str) -> None:
    bag = tmp_path / "c"
    sent = _write(bag, compression)
    with (bag / "c.mcap").open("rb") as f:
        reader = make_reader(f)
        summary = reader.get_summary()
        assert summary is not None
        schemas = {s.name: s for s in summary.schemas.values()}
        assert schemas["esc_interfaces/msg/PriorTable"].encoding == "ros2msg"
        assert b"float32[] scores" in schemas["esc_interfaces/msg/PriorTable"].data
        msgs = [(ch.topic, m.log_time, m.data) for _, ch, m in reader.iter_messages()]
        assert {ch.message_encoding for ch in summary.channels.values()} == {"cdr"}
        assert all("offered_qos_profiles" in ch.metadata for ch in summary.channels.values())
    assert sorted(msgs) == sorted(sent)
    if compression == "zstd":
        assert any(c.compression == "zstd" for c in summary.chunk_indexes)
    assert bag_info(bag).compression == compression


def test_the_custom_message_deserialises(tmp_path: Path) -> None:
    bag = tmp_path / "d"
    _write(bag)
    with BagReader(bag) as r:
        m = next(r.messages(["/esc/prior"]))
    msg = STORE.deserialize_cdr(m.data, m.msgtype)
    assert msg.labels == ["kitchen", "bathroom"]
    assert msg.scores.tolist() == pytest.approx([0.1, 0.9])


def test_info(tmp_path: Path) -> None:
    bag = tmp_path / "e"
    _write(bag)
    info = bag_info(bag)
    assert info.messages == 40
    assert {t.name: t.count for t in info.topics} == {"/esc/goal": 20, "/esc/prior": 20}
    assert info.duration_s == pytest.approx(1.9)
    assert info.size_bytes > 0


def test_existing_folder_is_never_overwritten(tmp_path: Path) -> None:
    bag = tmp_path / "f"
    _write(bag)
    before = (bag / "f.mcap").read_bytes()
    with pytest.raises(BagError, match="exists already"):
        BagWriter(bag)
    assert (bag / "f.mcap").read_bytes() == before


def test_uncreatable_folder_is_one_clear_error() -> None:
    # /proc refuses new folders even to root (CI runs as root, so no chmod trick).
    with pytest.raises(BagError, match="cannot create bag /proc/esc-bag"):
        BagWriter(Path("/proc/esc-bag"))


def test_truncated_file_is_refused(tmp_path: Path) -> None:
    bag = tmp_path / "g"
    _write(bag)
    data = (bag / "g.mcap").read_bytes()
    (bag / "g.mcap").write_bytes(data[: len(data) // 2])
    with pytest.raises(BagError, match="truncated"):
        BagReader(bag)


@pytest.mark.parametrize("make", ["missing", "no_metadata", "file", "garbage_metadata"])
def test_not_a_bag(tmp_path: Path, make: str) -> None:
    p = tmp_path / "x"
    if make == "no_metadata":
        p.mkdir()
    elif make == "file":
        p.write_text("hello")
    elif make == "garbage_metadata":
        p.mkdir()
        (p / "metadata.yaml").write_text("- 1\n- 2\n")
    with pytest.raises(BagError):
        BagReader(p)


def test_unknown_type_is_refused(tmp_path: Path) -> None:
    with BagWriter(tmp_path / "h") as w, pytest.raises(BagError, match="no message definition"):
        w.add_topic("/x", "nonexistent_msgs/msg/Thing")


def test_unknown_compression(tmp_path: Path) -> None:
    with pytest.raises(BagError, match="unknown compression"):
        BagWriter(tmp_path / "i", "lz5")
