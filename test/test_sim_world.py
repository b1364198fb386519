"""The PyBullet world: camera geometry, collision, determinism, the semantic sensor."""

from __future__ import annotations

import math

import numpy as np
import pytest
from test_navgrid import one_room_house, toilet

from esc.sim.config import SimConfig
from esc.sim.generate import generate_house
from esc.sim.world import FLOOR_ID_BASE, WALL_ID_BASE, World

SMALL = SimConfig(image_width=160, image_height=120)

@pytest.mark.parametrize("x", [1.0, 2.5, 4.0])
def test_wall_reads_back_at_its_distance(room: World, x: float) -> None:
    room.pose = (x, 2.0, 0.0)  # facing +x, the wall face at x = 5.95
    _, depth, inst = room.render()
    k = room.intrinsics
    row = depth[round(k.cy), :]
    z = 5.95 - x
    assert row[round(k.cx)] == pytest.approx(z, abs=3e-3)  # 24-bit depth buffer
    # z-depth, not ray length: constant along the row where it sees the front wall (the side
    # walls are 1.95 m to either side).
    half = min(int(k.fx * 1.9 / z) - 2, int(k.cx) - 1)
    centre = row[int(k.cx) - half:int(k.cx) + half]
    assert np.ptp(centre) < 3e-3 and centre.size > 20
    assert inst[round(k.cy), round(k.cx)] == WALL_ID_BASE  # room 0's walls


def test_depth_is_clipped_at_the_range(room: World) -> None:
    room.pose = (0.5, 2.0, 0.0)  # 5.45 m to the wall: beyond the 5 m range
    _, depth, _ = room.render()
    assert float(depth.max()) <= 5.0 + 1e-6
    assert depth[60, 80] == pytest.approx(5.0, abs=1e-4)


def test_intrinsics_match_the_field_of_view() -> None:
    # A toilet 1 m to the side of the optical axis at 3 m: its edge column is cx + fx * X / Z.
    house = one_room_house([toilet(4.0, 1.0)])  # footprint y in [0.65, 1.35]
    w = World(SMALL, house)
    try:
        w.pose = (1.0, 2.0, 0.0)
        _, _depth, inst = w.render()
        k = w.intrinsics
        assert k.hfov_deg == pytest.approx(79.0)
        cols = np.nonzero((inst == 1).any(axis=0))[0]
        # Its side face at y = 1.35 (X = 0.65 m right of the axis) is seen from x = 3.8 to 4.2:
        # the far end, Z = 3.2 m, is the leftmost; the near right corner (y = 0.65, X = 1.35,
        # Z = 2.8 m) the rightmost.
        assert cols.min() == pytest.approx(k.cx + k.fx * 0.65 / 3.2, abs=1.5)
        assert cols.max() == pytest.approx(k.cx + k.fx * 1.35 / 2.8, abs=1.5)
        assert w.instances[1].category == "toilet"
        assert w.instances[FLOOR_ID_BASE].category == "floor"
    finally:
        w.close()


@pytest.mark.parametrize("speed", [0.25, 1.0, 1e6])
def test_robot_cannot_pass_a_wall_at_any_speed(room: World, speed: float) -> None:
    room.pose = (4.5, 2.0, 0.0)
    for _ in range(40):
        moved = room.step(speed, 0.0)
        assert moved <= room.config.max_step_m + 1e-9
    x = room.pose[0]
    assert 5.95 - room.config.robot_radius_m - 0.06 <= x <= 5.95 - room.config.robot_radius_m


def test_turn_is_clipped_and_nan_refused(room: World) -> None:
    room.pose = (3.0, 2.0, 0.0)
    room.step(0.0, math.radians(90))
    assert room.pose[2] == pytest.approx(math.radians(30))
    with pytest.raises(ValueError):
        room.step(math.nan, 0.0)
    assert room.pose[:2] == (3.0, 2.0)


def test_same_commands_same_poses() -> None:
    rng = np.random.default_rng(3)
    cmds = [(float(rng.uniform(-0.1, 0.3)), float(rng.uniform(-0.6, 0.6))) for _ in range(150)]
    traces = []
    for _ in range(2):
        w = World(SMALL, generate_house(4))
        traces.append([(w.step(f, t), w.pose)[1] for f, t in cmds])
        w.close()
    assert traces[0] == traces[1]
    assert len(set(traces[0])) > 50  # it really moved


def test_semantic_sensor_labels_every_visible_pixel() -> None:
    w = World(SMALL, generate_house(2))
    try:
        seen: set[str] = set()
        for _ in range(12):
            w.step(0.0, math.radians(30))
            _, _, inst = w.render()
            ids = set(np.unique(inst).tolist()) - {0}
            assert ids <= set(w.instances)
            seen |= {w.instances[i].category for i in ids}
        assert {"floor", "wall"} <= seen and len(seen) > 3
    finally:
        w.close()
