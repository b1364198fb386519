"""Semantic map fusion on literal cases."""

from __future__ import annotations

import math

import numpy as np
import pytest

from esc.camera import CameraIntrinsics
from esc.mapping.projection import map_T_camera
from esc.mapping.semantic import SemanticMap, box_center_depth, pixel_to_map


def _map() -> SemanticMap:
    return SemanticMap((100, 100), 0.05, (0.0, 0.0), merge_distance_m=0.8)


def test_same_label_nearby_fuses_keeping_the_best_score() -> None:
    m = _map()
    a = m.add_object("toilet", 0.7, (2.0, 2.0, 0.4))
    b = m.add_object("toilet", 0.9, (2.3, 2.0, 0.4))
    assert a is b and len(m.instances) == 1
    assert a.score == 0.9 and a.observations == 2
    assert a.position[0] == pytest.approx((2.0 * 0.7 + 2.3 * 0.9) / 1.6)
    m.add_object("sink", 0.8, (2.1, 2.0, 0.8))  # another label: another instance
    m.add_object("toilet", 0.8, (4.0, 2.0, 0.4))  # too far: another instance
    assert [i.label for i in m.instances] == ["toilet", "sink", "toilet"]


def test_room_cells_take_the_label_with_most_evidence() -> None:
    m = _map()
    xy = np.array([[1.02, 1.02], [1.03, 1.03], [1.07, 1.02], [9.0, 9.0]])
    assert m.add_room("kitchen", 0.7, xy) == 2  # two points share a cell; one is off the grid
    assert m.room_labels == ["kitchen"] and m.room_ids[20, 20] == 1
    assert m.room_confidence[20, 20] == pytest.approx(0.7)  # seen once, by one room
    assert m.add_room("bathroom", 0.6, xy[:1]) == 1
    assert m.room_ids[20, 20] == 1  # 0.7 of kitchen against 0.6 of bathroom
    assert m.room_confidence[20, 20] == pytest.approx(0.7 * 0.7 / 1.3)
    m.add_room("bathroom", 0.8, xy[:1])
    assert m.room_ids[20, 20] == 2 and m.room_ids[20, 21] == 1  # 1.4 against 0.7
    assert m.room_confidence[20, 20] == pytest.approx(0.7 * 1.4 / 2.1)


def test_box_centre_projects_through_depth() -> None:
    k = CameraIntrinsics.from_hfov(64, 48, 79.0)
    depth = np.full((48, 64), np.inf, np.float32)
    depth[20:30, 40:50] = 3.0  # the object, right of centre
    depth[24, 45] = np.nan  # a hole must not matter
    z = box_center_depth(depth, 45.0, 25.0, 10.0, 10.0, max_depth_m=5.0)
    assert z == pytest.approx(3.0)
    x, y, h = pixel_to_map(45.0, 25.0, z, k, map_T_camera(1.0, 1.0, 0.0, 0.88))
    assert x == pytest.approx(4.0)  # 3 m ahead
    assert y == pytest.approx(1.0 - (45.0 - k.cx) * 3.0 / k.fx)  # to the right is -y
    assert h == pytest.approx(0.88 - (25.0 - k.cy) * 3.0 / k.fy)
    # the long-range rule's input: no depth within range at the centre
    assert math.isnan(box_center_depth(depth, 10.0, 10.0, 6.0, 6.0, max_depth_m=5.0))


def test_room_box_labels_the_floor_it_sees() -> None:
    k = CameraIntrinsics.from_hfov(64, 48, 79.0)
    depth = np.full((48, 64), np.nan, np.float32)
    for v in range(31, 48):
        depth[v, :] = 0.88 * k.fy / (v - k.cy)
    m = SemanticMap((200, 200), 0.05, (-5.0, -5.0))
    n = m.add_room_box("bedroom", 0.75, depth, (32.0, 40.0, 64.0, 16.0), k,
                       map_T_camera(0.0, 0.0, 0.0, 0.88), max_depth_m=5.0)
    assert n > 100
    _ii, jj = np.nonzero(m.room_ids == 1)
    xs = -5.0 + (jj + 0.5) * 0.05
    assert xs.min() > 1.0 and xs.max() < 5.0  # the floor between 1.4 m and the range
    assert m.add_room_box("bedroom", 0.75, depth, (200.0, 200.0, 5.0, 5.0), k,
                          map_T_camera(0.0, 0.0, 0.0, 0.88), 5.0) == 0  # off the image


def test_an_instance_extent_is_the_box_at_the_objects_own_depth() -> None:
    """A cushion 2 m ahead in front of a wall 3 m ahead: the box covers both, and the extent
    keeps the cushion's cells only (and none of the floor)."""
    from esc.camera import CameraIntrinsics
    from esc.mapping.projection import map_T_camera
    from esc.mapping.semantic import fuse_detections
    from esc.perception.detection import Detection

    k = CameraIntrinsics.from_hfov(64, 48, 79.0)
    depth = np.full((48, 64), 3.0, np.float32)  # the wall behind
    depth[20:30, 26:38] = 2.0  # the cushion
    t = map_T_camera(0.0, 0.0, 0.0, 0.88)
    m = SemanticMap((100, 100), 0.05, (0.0, -2.5))
    box = (32.0, 25.0, 20.0, 16.0)  # centre, size (px): wider than the cushion
    assert fuse_detections(m, [Detection("cushion", 0.8, box)], False, depth, k, t, 5.0) == 1
    inst = m.instances[0]
    assert inst.cells
    ii, jj = np.divmod(np.array(sorted(inst.cells)), 100)
    xs = 0.0 + (jj + 0.5) * 0.05
    assert np.all(np.abs(xs - 2.0) <= 0.1)  # at the cushion's depth, not the wall's
    ys = -2.5 + (ii + 0.5) * 0.05
    half = 6 * 2.0 / k.fx  # 6 px either side of the axis at 2 m
    assert ys.min() >= -half - 0.1 and ys.max() <= half + 0.1


def test_an_extent_is_taken_at_the_objects_front_when_the_box_centre_sees_through_it() -> None:
    """A chair's box: its back and legs at 2 m frame a gap through which the box centre sees
    the wall at 3 m. The instance's position follows the box centre (the paper's rule); its
    extent is taken at the front of what the box holds above the floor, the chair's cells."""
    from esc.camera import CameraIntrinsics
    from esc.mapping.projection import map_T_camera
    from esc.mapping.semantic import fuse_detections
    from esc.perception.detection import Detection

    k = CameraIntrinsics.from_hfov(64, 48, 79.0)
    depth = np.full((48, 64), 3.0, np.float32)  # the wall
    depth[16:34, 24:28] = depth[16:34, 36:40] = depth[16:20, 24:40] = 2.0  # the chair's frame
    t = map_T_camera(0.0, 0.0, 0.0, 0.88)
    m = SemanticMap((100, 100), 0.05, (0.0, -2.5))
    box = (32.0, 25.0, 16.0, 18.0)
    assert fuse_detections(m, [Detection("chair", 0.8, box)], False, depth, k, t, 5.0) == 1
    inst = m.instances[0]
    assert inst.position[0] > 2.5  # the box centre's depth: the wall behind
    _, jj = np.divmod(np.array(sorted(inst.cells)), 100)
    assert np.all(np.abs(0.0 + (jj + 0.5) * 0.05 - 2.0) <= 0.1)  # the extent: the chair
