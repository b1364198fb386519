"""The esc command line: one clear line and exit 2 on bad input, never a traceback."""

from __future__ import annotations

import json
from pathlib import Path

import pytest
from helpers import esc_cli

from esc.bag import BagWriter
from esc.bag.types import typestore


def _one_line_error(proc: object, needle: str) -> None:
    assert proc.returncode == 2, proc.stderr  # type: ignore[attr-defined]
    err = proc.stderr.strip()  # type: ignore[attr-defined]
    assert "Traceback" not in err
    assert err.startswith("esc: error: ") and needle in err, err
    assert len(err.splitlines()) == 1, err


def _small_bag(path: Path) -> None:
    store = typestore()
    with BagWriter(path) as w:
        w.add_topic("/esc/goal", "std_msgs/msg/String")
        for i in range(3):
            msg = store.types["std_msgs/msg/String"](data=f"g{i}")
            w.write("/esc/goal", 10**9 * (i + 1), bytes(store.serialize_cdr(msg,
                                                                            "std_msgs/msg/String")))


def test_bag_info_text_and_json(tmp_path: Path) -> None:
    _small_bag(tmp_path / "b")
    proc = esc_cli("bag", "info", str(tmp_path / "b"), "--json")
    assert proc.returncode == 0, proc.stderr
    assert "/esc/goal" in proc.stdout and "Duration:" in proc.stdout
    obj = json.loads(proc.stdout.strip().splitlines()[-1])
    assert obj["messages"] == 3 and obj["duration_s"] == pytest.approx(2.0)
    assert obj["topics"][0]["name"] == "/esc/goal" and obj["topics"][0]["count"] == 3


@pytest.mark.parametrize("case", ["missing", "truncated", "not_a_bag"])
def test_bag_info_bad_input(tmp_path: Path, case: str) -> None:
    bag = tmp_path / "b"
    if case == "truncated":
        _small_bag(bag)
        data = (bag / "b.mcap").read_bytes()
        (bag / "b.mcap").write_bytes(data[:-40])
    elif case == "not_a_bag":
        bag.mkdir()
    needle = {"missing": "no bag at", "truncated": "truncated", "not_a_bag": "no metadata"}[case]
    _one_line_error(esc_cli("bag", "info", str(bag)), needle)


def test_record_never_overwrites(tmp_path: Path, ros_env: dict[str, str]) -> None:
    _small_bag(tmp_path / "b")
    before = (tmp_path / "b" / "b.mcap").read_bytes()
    _one_line_error(esc_cli("bag", "record", str(tmp_path / "b"), env=ros_env), "exists already")
    assert (tmp_path / "b" / "b.mcap").read_bytes() == before


def test_record_unwritable_folder(ros_env: dict[str, str]) -> None:
    _one_line_error(esc_cli("bag", "record", "/proc/esc/bag", env=ros_env), "cannot create")


def test_record_unknown_topic(tmp_path: Path, ros_env: dict[str, str]) -> None:
    proc = esc_cli("bag", "record", str(tmp_path / "r"), "--topics", "/no/such/topic",
                   "--discovery-timeout", "1", env=ros_env)
    _one_line_error(proc, "unknown topic(s) /no/such/topic")
    assert not (tmp_path / "r").exists(), "an empty bag was left behind"


def test_record_relative_topic(tmp_path: Path, ros_env: dict[str, str]) -> None:
    _one_line_error(esc_cli("bag", "record", str(tmp_path / "r"), "--topics", "odom",
                            env=ros_env), "absolute")


def test_play_unknown_topic_and_type(tmp_path: Path, ros_env: dict[str, str]) -> None:
    _small_bag(tmp_path / "b")
    _one_line_error(esc_cli("bag", "play", str(tmp_path / "b"), "--topics", "/x", env=ros_env),
                    "not in the bag")
    # A bag with a type this machine does not have installed.
    store = typestore()
    from rosbags.typesys import get_types_from_msg

    store.register(get_types_from_msg("int32 a", "alien_msgs/msg/Thing"))
    bag = tmp_path / "alien"
    from rosbags.rosbag2 import StoragePlugin, Writer

    with Writer(bag, version=9, storage_plugin=StoragePlugin.MCAP) as w:
        conn = w.add_connection("/thing", "alien_msgs/msg/Thing", typestore=store)
        msg = store.types["alien_msgs/msg/Thing"](a=1)
        w.write(conn, 1, bytes(store.serialize_cdr(msg, "alien_msgs/msg/Thing")))
    _one_line_error(esc_cli("bag", "play", str(bag), env=ros_env), "not installed")


def test_play_paced_by_a_played_or_missing_topic(tmp_path: Path, ros_env: dict[str, str]) -> None:
    _small_bag(tmp_path / "b")
    _one_line_error(esc_cli("bag", "play", str(tmp_path / "b"), "--pace-by", "/esc/goal",
                            env=ros_env), "cannot pace by /esc/goal: it is played")
    _one_line_error(esc_cli("bag", "play", str(tmp_path / "b"), "--pace-by", "/esc/action",
                            env=ros_env), "cannot pace by /esc/action: it is not in the bag")
    _one_line_error(esc_cli("bag", "play", str(tmp_path / "b"), "--topics", "/esc/goal",
                            "--pace-by", "/esc/goal", "--pace-timeout", "0", env=ros_env),
                    "pace time-out must be > 0")


def test_launch_bad_param_file(tmp_path: Path, ros_env: dict[str, str]) -> None:
    bad = tmp_path / "p.yaml"
    bad.write_text("planner_node:\n  method: esc\n")
    _one_line_error(esc_cli("launch", "--params", str(bad), env=ros_env), "ros__parameters")


def test_parse_sets() -> None:
    from esc.commands import UserError
    from esc.commands.graph import parse_sets

    nodes = ["perception_node", "sim_bridge_node"]
    assert parse_sets(["perception_node.backend=transformers", "perception_node.threshold=0.5",
                       "sim_bridge_node.mode=lockstep"], nodes) == {
        "perception_node": {"backend": "transformers", "threshold": 0.5},
        "sim_bridge_node": {"mode": "lockstep"}}
    for bad, why in (("perception_node.threshold", "NODE.PARAM=VALUE"),
                     ("threshold=0.5", "NODE.PARAM=VALUE"),
                     ("camera_node.fps=5", "no node 'camera_node'"),
                     # a name the node does not declare: rclpy would drop it silently
                     ("perception_node.noise=perfect",
                      r"perception_node has no parameter 'noise' \(did you mean sim.noise")):
        with pytest.raises(UserError, match=why):
            parse_sets([bad], nodes)
    # a backend's own parameters and the common ones are known
    assert parse_sets(["perception_node.sim.noise=perfect", "sim_bridge_node.use_sim_time=1"],
                      nodes) == {"perception_node": {"sim.noise": "perfect"},
                                 "sim_bridge_node": {"use_sim_time": 1}}


def test_info_json() -> None:
    proc = esc_cli("info", "--json")
    assert proc.returncode == 0, proc.stderr
    obj = json.loads(proc.stdout.strip().splitlines()[-1])
    assert all(obj["executables"].values()), obj["executables"]
    assert obj["topics"] >= 15


def test_record_closes_the_bag_on_sigterm(tmp_path: Path, ros_env: dict[str, str]) -> None:
    import signal
    import subprocess
    import sys

    bag = tmp_path / "t"
    proc = subprocess.Popen([sys.executable, "-m", "esc.cli", "bag", "record", str(bag)],
                            env=ros_env, text=True, stdout=subprocess.PIPE,
                            stderr=subprocess.STDOUT)
    assert proc.stdout is not None
    for line in proc.stdout:
        if "recording to" in line:
            break
    proc.send_signal(signal.SIGTERM)
    out, _ = proc.communicate(timeout=30)
    assert proc.returncode == 0, out
    from esc.bag import bag_info

    info = bag_info(bag)  # a properly closed bag: footer and metadata written
    assert {t.name for t in info.topics} >= {"/esc/goal", "/camera/color/image_raw"}
