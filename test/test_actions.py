"""The benchmark's discrete action space (Habitat's): the world, the policy, the mapping."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest
from test_navgrid import one_room_house

from esc.actions import NavAction
from esc.eval.scenes import mapping_for_sim
from esc.mapping.config import MappingConfig
from esc.mapping.grid import FREE, OCCUPIED
from esc.mapping.mapper import Mapper, camera_pose
from esc.sim.config import SimConfig
from esc.sim.world import World

SMALL = SimConfig(image_width=160, image_height=120)


def test_parse_names_and_numbers() -> None:
    assert NavAction.parse("move_forward") is NavAction.MOVE_FORWARD
    assert NavAction.parse(5) is NavAction.LOOK_DOWN
    assert NavAction.parse("3") is NavAction.TURN_RIGHT
    with pytest.raises(ValueError, match=r"unknown action 'jump'.*0 STOP"):
        NavAction.parse("jump")
    with pytest.raises(ValueError, match="unknown action 9"):
        NavAction.parse(9)


def test_forward_is_a_whole_step(room: World) -> None:
    room.place((1.0, 2.0, 0.0))
    assert room.act(NavAction.MOVE_FORWARD) == pytest.approx(0.25)
    assert room.pose == pytest.approx((1.25, 2.0, 0.0))
    assert room.collisions == 0


def test_forward_into_a_wall_stops_at_it(room: World) -> None:
    # Facing the wall at x = 5.95 head on: the 0.18 m robot stops at its face, nothing to
    # slide along; the step counts as a collision.
    room.place((5.6, 2.0, 0.0))
    moved = room.act(NavAction.MOVE_FORWARD)
    x, y, yaw = room.pose
    assert moved < 0.25 and x <= 5.95 - 0.18 + 1e-9 and x > 5.6
    assert (y, yaw) == pytest.approx((2.0, 0.0))
    assert room.collisions == 1
    before = room.pose
    assert room.act(NavAction.MOVE_FORWARD) == pytest.approx(0.0, abs=1e-9)
    assert room.pose == before and room.collisions == 2


def test_forward_at_a_slant_slides_along_the_wall(room: World) -> None:
    # 30 degrees off the wall at x = 5.95, 7 cm from touching it: as Habitat-sim's navmesh,
    # the step keeps its motion along the wall (all of its 0.125 m of y) and loses the rest.
    yaw = math.radians(30.0)
    room.place((5.7, 2.0, yaw))
    room.act(NavAction.MOVE_FORWARD)
    x, y, _ = room.pose
    assert 5.95 - 0.18 - 0.05 < x <= 5.95 - 0.18 + 1e-9
    assert y == pytest.approx(2.0 + 0.25 * math.sin(yaw))
    assert room.collisions == 1
    stops = World(dataclasses.replace(SMALL, allow_sliding=False), one_room_house())
    try:
        stops.place((5.7, 2.0, yaw))
        stops.act(NavAction.MOVE_FORWARD)
        assert stops.pose[1] < y  # without sliding it stops where it first touches
    finally:
        stops.close()


def test_twelve_turns_make_a_full_circle(room: World) -> None:
    room.place((3.0, 2.0, 0.3))
    yaws = []
    for _ in range(12):
        assert room.act(NavAction.TURN_LEFT) == 0.0
        yaws.append(room.pose[2])
    assert room.pose == pytest.approx((3.0, 2.0, 0.3), abs=1e-9)
    steps = np.diff(np.unwrap([0.3, *yaws]))
    assert steps == pytest.approx(np.full(12, math.radians(30.0)))
    for _ in range(12):
        room.act(NavAction.TURN_RIGHT)
    assert room.pose[2] == pytest.approx(0.3, abs=1e-9)


def test_look_down_tilts_the_camera_within_its_limit(room: World) -> None:
    room.place((3.0, 2.0, 0.0))
    assert room.mount().pitch_deg == 0.0
    room.act(NavAction.LOOK_DOWN)
    assert room.mount().pitch_deg == 30.0 and room.pose == (3.0, 2.0, 0.0)
    for _ in range(3):
        room.act(NavAction.LOOK_DOWN)
    assert room.mount().pitch_deg == 60.0  # max_tilt_deg
    for _ in range(5):
        room.act(NavAction.LOOK_UP)
    assert room.mount().pitch_deg == -60.0
    room.act(NavAction.STOP)
    assert room.mount().pitch_deg == -60.0 and room.pose == (3.0, 2.0, 0.0)
    room.place((3.0, 2.0, 0.0))  # a new episode levels the camera
    assert room.mount().pitch_deg == 0.0


def test_looking_down_sees_the_floor_nearer(room: World) -> None:
    # Level, the 0.88 m camera's lowest ray meets the floor about 1.4 m ahead; tilted 30
    # degrees down it sees the floor from about 0.55 m.
    room.place((1.0, 2.0, 0.0))
    _, level, _ = room.render()
    room.act(NavAction.LOOK_DOWN)
    _, down, _ = room.render()
    assert float(down[-1, 80]) < 0.9 < float(level[-1, 80])


def test_the_floor_maps_where_it_is_when_the_camera_tilts(room: World) -> None:
    """A tilted view mapped with the tilt (as TF gives it) puts the floor and the wall where
    the level view puts them; mapped as if level, it would not."""
    mcfg = dataclasses.replace(mapping_for_sim(MappingConfig(), room.config), size_m=8.0,
                               origin_x_m=-1.0, origin_y_m=-2.0, carve_free_rays=False)
    k = room.intrinsics
    pose = (2.5, 2.0, 0.0)
    room.place(pose)
    _, level, _ = room.render()
    room.act(NavAction.LOOK_DOWN)
    _, down, _ = room.render()
    tilted = Mapper(mcfg)
    tilted.update(down, k, pose, map_T_camera=room.map_T_optical())
    same = camera_pose(dataclasses.replace(mcfg, camera_pitch_deg=30.0), pose)
    assert np.allclose(same, room.map_T_optical())
    flat = Mapper(mcfg)
    flat.update(level, k, pose)
    wrong = Mapper(mcfg)
    wrong.update(down, k, pose)  # the tilt ignored
    grid_t, grid_f, grid_w = tilted.grid(), flat.grid(), wrong.grid()
    # Every floor cell the tilted view maps is floor: inside the room, never on a wall cell.
    res, (ox, oy) = mcfg.resolution_m, (mcfg.origin_x_m, mcfg.origin_y_m)
    ii, jj = np.nonzero(grid_t == FREE)
    xs, ys = ox + (jj + 0.5) * res, oy + (ii + 0.5) * res
    assert xs.size > 50
    assert (xs > 0.0).all() and (xs < 6.0).all() and (ys > 0.0).all() and (ys < 4.0).all()
    # Straight ahead (|y - 2| < 0.5 m, where the side walls are out of view) the only obstacle
    # is the far wall, its face at x = 5.95: the level and the tilted map put it there.
    rows = slice(int((1.5 - oy) / res), int((2.5 - oy) / res))

    def occupied_x(grid: np.ndarray) -> np.ndarray:
        return ox + (np.nonzero((grid[rows] == OCCUPIED).any(axis=0))[0] + 0.5) * res

    for grid in (grid_f, grid_t):
        xs_occ = occupied_x(grid)
        assert xs_occ.size and xs_occ.min() > 5.9 and xs_occ.max() < 6.1
    # Mapped as if level, the floor seen 1.5 m ahead would stand at the camera's height: an
    # obstacle in the middle of the room.
    assert occupied_x(grid_w).min() < 5.0
