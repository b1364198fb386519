"""Message <-> numpy conversions, including the bad input nodes must survive."""

from __future__ import annotations

import math

import numpy as np
import pytest
from nav_msgs.msg import Odometry

from esc.camera import CameraIntrinsics
from esc.frames import LINK_Q_OPTICAL
from esc.ros import convert
from esc.ros.tf import HAVE_TF2

pytestmark = pytest.mark.ros  # ROS message types or rclpy at module level

STAMP = convert.ns_to_time(1_500_000_000)


@pytest.mark.parametrize(("encoding", "dtype", "shape"), [
    ("rgb8", np.uint8, (4, 5, 3)),
    ("mono8", np.uint8, (4, 5)),
    ("32FC1", np.float32, (4, 5)),
    ("16UC1", np.uint16, (4, 5)),
    ("32SC1", np.int32, (4, 5)),
])
def test_image_roundtrip(encoding: str, dtype: type, shape: tuple[int, ...]) -> None:
    arr = (np.arange(np.prod(shape)) % 250).astype(dtype).reshape(shape)
    msg = convert.array_to_image(arr, encoding, STAMP, "cam")
    assert (msg.width, msg.height, msg.encoding, msg.header.frame_id) == (5, 4, encoding, "cam")
    np.testing.assert_array_equal(convert.image_to_array(msg), arr)


def test_padded_rows_are_read() -> None:
    msg = convert.array_to_image(np.ones((2, 3), np.uint8), "mono8", STAMP, "c")
    msg.step = 4
    msg.data = bytes([1, 1, 1, 9, 1, 1, 1, 9])
    np.testing.assert_array_equal(convert.image_to_array(msg), np.ones((2, 3)))


def test_bad_images_are_refused() -> None:
    good = convert.array_to_image(np.zeros((4, 5), np.float32), "32FC1", STAMP, "c")
    wrong = convert.array_to_image(np.zeros((4, 5, 3), np.uint8), "rgb8", STAMP, "c")
    with pytest.raises(convert.ConversionError, match="expected one of 32FC1"):
        convert.image_to_array(wrong, expected=("32FC1",))
    short = convert.array_to_image(np.zeros((4, 5), np.float32), "32FC1", STAMP, "c")
    short.data = bytes(10)
    with pytest.raises(convert.ConversionError, match="bytes"):
        convert.image_to_array(short)
    good.encoding = "yuv422_weird"
    with pytest.raises(convert.ConversionError, match="unsupported"):
        convert.image_to_array(good)
    huge = convert.array_to_image(np.zeros((1, 1), np.uint8), "mono8", STAMP, "c")
    huge.width, huge.height = 100_000, 100_000
    with pytest.raises(convert.ConversionError, match="outside"):
        convert.image_to_array(huge)
    with pytest.raises(convert.ConversionError, match="channel"):
        convert.array_to_image(np.zeros((2, 2), np.uint8), "rgb8", STAMP, "c")


def test_camera_info_roundtrip() -> None:
    k = CameraIntrinsics.from_hfov(640, 480, 79.0)
    msg = convert.camera_info_msg(k, STAMP, "cam")
    assert convert.intrinsics_from_msg(msg) == k
    msg.k = [0.0] * 9
    with pytest.raises(convert.ConversionError):
        convert.intrinsics_from_msg(msg)


@pytest.mark.parametrize("yaw", [0.0, 0.5, -2.0, math.pi - 1e-9])
def test_odometry_roundtrip(yaw: float) -> None:
    msg = convert.odometry_msg(1.5, -2.0, yaw, 0.2, 0.1, STAMP)
    assert (msg.header.frame_id, msg.child_frame_id) == ("odom", "base_link")
    x, y, back = convert.odometry_to_pose2d(msg)
    assert (x, y) == (1.5, -2.0)
    assert math.remainder(back - yaw, math.tau) == pytest.approx(0.0, abs=1e-9)


def test_bad_odometry() -> None:
    msg = Odometry()
    msg.pose.pose.position.x = float("nan")
    with pytest.raises(convert.ConversionError, match="not finite"):
        convert.odometry_to_pose2d(msg)
    msg = Odometry()
    msg.pose.pose.orientation.w = 0.5
    with pytest.raises(convert.ConversionError, match="norm"):
        convert.odometry_to_pose2d(msg)


@pytest.mark.parametrize(("field", "value"), [("x", 1e308), ("w", 1e308), ("z", -1e200),
                                              ("w", 3.0)])
def test_huge_odometry_quaternion_is_refused_not_an_overflow(field: str, value: float) -> None:
    """A quaternion component of 1e308 squared overflowed and killed planner and mapping."""
    msg = Odometry()
    setattr(msg.pose.pose.orientation, field, value)
    with pytest.raises(convert.ConversionError, match="unit quaternion"):
        convert.odometry_to_pose2d(msg)


def test_huge_odometry_position_is_refused() -> None:
    msg = convert.odometry_msg(1e300, 0.0, 0.0, 0.0, 0.0, STAMP)
    with pytest.raises(convert.ConversionError, match="beyond"):
        convert.odometry_to_pose2d(msg)


def test_grid_roundtrip() -> None:
    grid = np.array([[-1, 0, 100], [0, 0, -1]], np.int8)
    msg = convert.grid_to_msg(grid, 0.05, (-1.0, 2.0), STAMP)
    assert (msg.info.width, msg.info.height, msg.info.resolution) == (3, 2, pytest.approx(0.05))
    assert list(msg.data) == [-1, 0, 100, 0, 0, -1]  # row-major from cell (0, 0)
    np.testing.assert_array_equal(convert.msg_to_grid(msg), grid)
    msg.info.width = 4
    with pytest.raises(convert.ConversionError):
        convert.msg_to_grid(msg)


def test_time() -> None:
    assert convert.time_to_ns(convert.ns_to_time(12_345_678_901)) == 12_345_678_901


@pytest.mark.parametrize("resolution", [0.0, -0.05, math.nan])
def test_a_map_without_a_positive_resolution_is_refused(resolution: float) -> None:
    from esc_interfaces.msg import FrontierArray, SemanticMap

    grid = convert.grid_to_msg(np.zeros((2, 3), np.int8), 0.05, (0.0, 0.0), STAMP)
    grid.info.resolution = resolution
    semantic, frontiers = SemanticMap(), FrontierArray()
    semantic.header.frame_id = frontiers.header.frame_id = grid.header.frame_id
    with pytest.raises(convert.ConversionError, match="resolution"):
        convert.planner_view(grid, semantic, frontiers)


def test_semantic_markers_draw_objects_and_rooms_in_the_map_frame() -> None:
    from std_msgs.msg import Header
    from visualization_msgs.msg import Marker

    from esc.mapping.semantic import SemanticMap

    sem = SemanticMap((8, 8), 0.5, (-2.0, -2.0))
    sem.add_object("toilet", 0.9, (1.0, 0.5, 0.4))
    sem.add_object("sink", 0.8, (-1.0, 1.5, 0.9))
    sem.room_labels = ["bathroom", "hallway"]
    sem.room_ids[:4, :] = 1  # rows 0-3 (y -2 .. 0): bathroom
    sem.room_ids[4:, :2] = 2  # rows 4-7, columns 0-1: hallway
    header = Header(frame_id="map")
    arr = convert.semantic_markers(sem, header, stride=2)
    assert arr.markers[0].action == Marker.DELETEALL
    by_ns: dict[str, list[Marker]] = {}
    for m in arr.markers[1:]:
        by_ns.setdefault(m.ns, []).append(m)
        assert m.header.frame_id == "map"
    assert [m.text for m in by_ns["object_labels"]] == ["toilet (1)", "sink (1)"]
    toilet = by_ns["objects"][0]
    assert (toilet.pose.position.x, toilet.pose.position.y) == (1.0, 0.5)
    assert by_ns["object_labels"][0].pose.position.z == pytest.approx(0.75)
    assert toilet.pose.position.z == pytest.approx(0.4)  # the label's pose is its own
    rooms = {m.id: m for m in by_ns["rooms"]}
    # One cube per 2 x 2 block: bathroom 2 block rows x 4 block columns, hallway 2 x 1.
    assert len(rooms[1].points) == 8 and len(rooms[2].points) == 2
    assert rooms[1].scale.x == pytest.approx(1.0)
    # Block (0, 0) covers cells 0-1: its centre is the corner + 1 cell side (0.5 m).
    assert (rooms[1].points[0].x, rooms[1].points[0].y) == (pytest.approx(-1.5),
                                                           pytest.approx(-1.5))
    assert all(p.y < 0 for p in rooms[1].points) and all(p.x < -1 for p in rooms[2].points)
    labels = {m.text: m for m in by_ns["room_labels"]}
    assert set(labels) == {"bathroom", "hallway"}
    assert rooms[1].color.r == labels["bathroom"].color.r  # one colour per label


# -- the messages the nodes publish ----------------------------------------------------------
def test_semantic_map_and_frontier_messages_of_the_mapping_node() -> None:
    from esc.mapping.frontiers import Frontier
    from esc.mapping.semantic import SemanticMap

    sem = SemanticMap((4, 4), 0.05, (-0.1, -0.1))
    sem.add_object("chair", 0.7, (0.02, 0.04, 0.3), np.array([10, 11, 14]))
    grid_msg = convert.grid_to_msg(np.zeros((4, 4), np.int8), 0.05, (-0.1, -0.1),
                                   convert.ns_to_time(5), "map")
    sight = np.zeros((4, 4), bool)
    sight[0, :] = True  # a wall along the first row
    msg = convert.semantic_map_msg(sem, grid_msg, sight)
    assert msg.header.frame_id == "map" and msg.info.width == 4
    assert [(o.label, o.observations) for o in msg.objects] == [("chair", 1)]
    assert (msg.objects[0].position.x, msg.objects[0].position.z) == (0.02, 0.3)
    assert len(msg.room_ids) == len(msg.room_confidence) == 16
    fronts = [Frontier(0, (1.0, 2.0), 12, 3.5, (0, 0)), Frontier(1, (0.0, 0.0), 90, math.inf,
                                                                   (1, 1))]
    arr = convert.frontier_array_msg(fronts, grid_msg.header)
    assert [f.candidate for f in arr.frontiers] == [True, False]
    assert math.isnan(arr.frontiers[0].total_loss) and arr.frontiers[0].size_cells == 12
    view = convert.planner_view(grid_msg, msg, arr)  # and back: the planner's decoding
    assert [f.id for f in view.frontiers] == [0, 1] and view.objects[0].label == "chair"
    assert (view.objects[0].id, view.objects[0].cells) == (1, (10, 11, 14))  # its extent
    assert view.sight is not None and view.sight.tolist() == sight.tolist()
    msg.sight_blocked = b"\x01" * 5  # a layer of another size is refused, not misread
    with pytest.raises(convert.ConversionError, match="sight layer of 5 cells for a 4x4"):
        convert.planner_view(grid_msg, msg, arr)
    markers = convert.frontier_markers(fronts, grid_msg.header).markers
    assert markers[0].action == markers[0].DELETEALL and markers[0].ns == "frontiers"
    assert [round(m.scale.x, 6) for m in markers[1:]] == [0.22, 0.6]  # 0.1 + 0.01/cell, capped


def test_planner_messages() -> None:
    from esc.planner.policy import Candidate, FrontierChoice

    pose = convert.pose_stamped_msg(1.0, 2.0, 0.0, convert.ns_to_time(7), "map")
    q = pose.pose.orientation
    assert (q.x, q.y, q.z, q.w) == (0.0, 0.0, 0.0, 1.0) and pose.header.frame_id == "map"
    turned = convert.pose_stamped_msg(0.0, 0.0, math.pi / 2, convert.ns_to_time(7), "map")
    assert abs(convert.quaternion_to_yaw(turned.pose.orientation) - math.pi / 2) < 1e-12
    act = convert.nav_action_msg(2, 1_500_000_000)
    assert act.action == 2 and (act.header.stamp.sec, act.header.stamp.nanosec) == (1, 5 * 10**8)
    cmd = convert.twist_msg(0.25, -0.5)
    assert (cmd.linear.x, cmd.angular.z, cmd.linear.y) == (0.25, -0.5, 0.0)
    cands = [Candidate(1.0, 2.0, 3.0, 0.5, {"distance": 0.4, "object": 0.1}),
             Candidate(4.0, 5.0, 6.0, 0.9, {"distance": 0.9})]
    choice = FrontierChoice(13, 1.0, 2.0, "esc", cands, 0, 0.5, {})
    arr = convert.scored_frontiers_msg(choice, pose.header, "onehot")
    assert list(arr.rule_names) == ["distance", "object"] and arr.chosen_id == 0
    assert [[round(v, 6) for v in f.rule_losses] for f in arr.frontiers] == [[0.4, 0.1],
                                                                            [0.9, 0.0]]
    assert (arr.method, arr.solver, arr.has_choice) == ("esc", "onehot", True)
    mk = convert.scored_frontier_markers(choice, pose.header).markers
    assert [m.scale.x for m in mk[1:]] == [0.5, 0.25] and mk[0].ns == "scored_frontiers"


def test_prior_table_roundtrip_and_check() -> None:
    from esc.reasoning.service import PriorResult

    r = PriorResult("toilet", "room", ["bathroom", "kitchen"], [1.0, 0.25], "embedding", "m",
                    "v1", True, 0.0)
    msg = convert.prior_table_msg(r, convert.ns_to_time(0))
    assert (msg.goal, msg.kind, msg.backend, msg.prompt_version) == ("toilet", "room",
                                                                     "embedding", "v1")
    assert convert.prior_scores(msg) == {"bathroom": 1.0, "kitchen": 0.25}
    msg.scores = [1.0, 1.5]
    with pytest.raises(convert.ConversionError, match="outside"):
        convert.prior_scores(msg)


def test_sim_bridge_messages() -> None:
    from esc.sim.episodes import Episode
    from esc.sim.metrics import EpisodeResult
    from esc.sim.world import Instance

    ep = Episode("e1", 3, "digest", (0.0, 0.0, 0.0), "bed", 4.0)
    res = EpisodeResult(True, 0.5, 0.6, 4.0, math.inf, 8.0, 40, True, True, False, [math.inf, 2.0])
    m = convert.episode_metrics_msg(ep, "stopped", res, convert.ns_to_time(0))
    assert (m.episode_id, m.house_seed, m.goal, m.reason) == ("e1", 3, "bed", "stopped")
    assert m.distance_to_goal_m == convert.NO_DISTANCE_M
    assert list(m.frontier_distances_m) == [convert.NO_DISTANCE_M, 2.0]
    t = convert.instance_table_msg(3, [Instance(9, "bed", "bedroom_1", "bedroom"),
                                       Instance(2, "sofa", "living_1", "living room")],
                                   convert.ns_to_time(0))
    assert list(t.ids) == [2, 9] and list(t.categories) == ["sofa", "bed"]
    assert convert.instance_table(t)[1] == {2: "living room", 9: "bedroom"}


def test_twist_values_read_both_vectors() -> None:
    msg = convert.twist_msg(0.5, -1.0)
    msg.linear.y, msg.angular.x = 2.0, 3.0
    assert convert.twist_values(msg) == ((0.5, 2.0, 0.0), (3.0, 0.0, -1.0))


@pytest.mark.skipif(not HAVE_TF2, reason="tf2_msgs is not installed")
def test_sim_bridge_tf_messages() -> None:
    from esc.frames import CameraMount, planar_T

    mount = CameraMount(0.88, 0.1, 30.0)
    robot = convert.robot_tf_msg(1.0, 2.0, 0.5, mount.base_T_link(), STAMP)
    pairs = [(t.header.frame_id, t.child_frame_id) for t in robot.transforms]
    assert pairs == [("odom", "base_link"), ("base_link", "camera_link")]
    assert all(t.header.stamp == STAMP for t in robot.transforms)
    np.testing.assert_allclose(convert.transform_to_matrix(robot.transforms[0]),
                               planar_T(1.0, 2.0, 0.5), atol=1e-12)
    np.testing.assert_allclose(convert.transform_to_matrix(robot.transforms[1]),
                               mount.base_T_link(), atol=1e-12)
    static = convert.static_tf_msg(STAMP)
    pairs = [(t.header.frame_id, t.child_frame_id) for t in static.transforms]
    assert pairs == [("map", "odom"), ("camera_link", "camera_color_optical_frame")]
    np.testing.assert_allclose(convert.transform_to_matrix(static.transforms[0]),
                               np.eye(4), atol=1e-12)
    q = static.transforms[1].transform.rotation
    assert (q.x, q.y, q.z, q.w) == pytest.approx(LINK_Q_OPTICAL)
