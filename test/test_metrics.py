"""Habitat's ObjectNav metric definitions on hand-built cases."""

from __future__ import annotations

import math

import numpy as np
import pytest
from test_navgrid import one_room_house, toilet

from esc.sim.metrics import (
    EpisodeMeter,
    GoalField,
    StepInfo,
    goal_pixel_fraction,
)
from esc.sim.navgrid import NavGrid

HOUSE = one_room_house([toilet(5.0, 2.0)])  # footprint x in [4.8, 5.2]: view points x >= 3.8
NAV = NavGrid.from_house(HOUSE)
FIELD = GoalField(HOUSE, NAV, "toilet")
START = (1.0, 2.0)
D0 = FIELD.at(*START)


def _walk(meter: EpisodeMeter, xs: list[float], y: float = 2.0, stop: bool = True) -> None:
    for k, x in enumerate(xs):
        meter.update(StepInfo(x, y, stopped=stop and k == len(xs) - 1))


def test_d0_is_the_straight_line_to_the_nearest_view_point() -> None:
    assert pytest.approx(3.8 - 1.0, abs=0.06) == D0


def test_shortest_path_and_stop_at_the_goal_is_spl_one() -> None:
    m = EpisodeMeter(FIELD, D0, START)
    _walk(m, [1.25 + 0.25 * k for k in range(12)])  # ends at x = 4.0, on a view point
    r = m.result()
    assert r.success and r.stopped and r.steps == 12
    assert r.path_length_m == pytest.approx(3.0)
    assert r.spl == pytest.approx(D0 / 3.0)  # a bit of overshoot: p = 3.0 > d0 = 2.8
    assert r.distance_to_goal_m < 0.1
    assert r.softspl == pytest.approx((1 - r.distance_to_goal_m / D0) * D0 / 3.0)


def test_detour_lowers_spl_by_the_path_ratio() -> None:
    m = EpisodeMeter(FIELD, D0, START)
    xs = [1.0 - 0.25 * k for k in range(1, 3)] + [0.5 + 0.25 * k for k in range(1, 15)]
    _walk(m, xs)  # 0.5 m back, then to x = 4.0
    r = m.result()
    assert r.success
    assert r.path_length_m == pytest.approx(0.5 + 3.5)
    assert r.spl == pytest.approx(D0 / 4.0)


def test_stop_short_fails_but_softspl_counts_progress() -> None:
    m = EpisodeMeter(FIELD, D0, START)
    _walk(m, [1.25 + 0.25 * k for k in range(6)])  # stops at x = 2.5, 1.3 m short
    r = m.result()
    assert not r.success and r.spl == 0.0
    progress = 1 - r.distance_to_goal_m / D0
    assert r.distance_to_goal_m == pytest.approx(1.3, abs=0.06)
    assert r.softspl == pytest.approx(progress * D0 / max(D0, 1.5))


def test_reaching_the_goal_without_stop_is_no_success() -> None:
    m = EpisodeMeter(FIELD, D0, START, max_steps=12)
    _walk(m, [1.25 + 0.25 * k for k in range(12)], stop=False)
    assert m.done and not m.result().success and not m.result().stopped
    with pytest.raises(RuntimeError):
        m.update(StepInfo(4.0, 2.0))


def test_stuck_within_one_metre_for_400_steps() -> None:
    m = EpisodeMeter(FIELD, D0, START)
    rng = np.random.default_rng(0)
    for _ in range(399):
        m.update(StepInfo(1.0 + rng.uniform(-0.4, 0.4), 2.0 + rng.uniform(-0.4, 0.4)))
    assert not m.result().stuck  # 399 steps: not yet
    m.update(StepInfo(1.1, 2.1))
    assert m.result().stuck
    free = EpisodeMeter(FIELD, D0, START)
    for k in range(450):  # pacing 2 m back and forth is not stuck
        free.update(StepInfo(1.0 + 2.0 * abs(math.sin(k / 20)), 2.0))
    assert not free.result().stuck


def test_goal_in_view_and_frontier_distances() -> None:
    m = EpisodeMeter(FIELD, D0, START)
    img = np.zeros((480, 640), np.int32)
    img[:4, :4] = 1  # 16 pixels of the toilet: a speck
    m.update(StepInfo(1.0, 2.0, goal_pixels_fraction=goal_pixel_fraction(img, {1})))
    assert not m.result().goal_ever_in_view
    img[:10, :10] = 1
    m.update(StepInfo(1.0, 2.0, goal_pixels_fraction=goal_pixel_fraction(img, {1}),
                      chosen_frontier=(2.0, 2.0)))
    m.update(StepInfo(1.0, 2.0, chosen_frontier=(2.0, 2.0)))  # same frontier: counted once
    m.update(StepInfo(1.0, 2.0, chosen_frontier=(3.9, 2.0)))
    r = m.result()
    assert r.goal_ever_in_view
    assert r.frontier_distances_m == pytest.approx([1.8, 0.0], abs=0.06)  # (3.9, 2): a view pt


def test_bad_d0() -> None:
    with pytest.raises(ValueError):
        EpisodeMeter(FIELD, 0.0, START)


def test_frontier_distance_to_the_goal_object_is_to_the_object_not_its_view_points() -> None:
    # The toilet's footprint is x in [4.8, 5.2], y in [1.65, 2.35]; the 0.18 m robot gets to
    # 0.18 m (+ a grid cell) of its face. From (1.0, 2.0) straight at it: 3.8 m to its face,
    # to within the definition's 0.1 m rim and half a cell of fast marching.
    d = FIELD.object_distance_at(1.0, 2.0)
    assert 3.8 - 0.15 <= d <= 3.8 + 0.05
    assert FIELD.at(1.0, 2.0) == pytest.approx(2.8, abs=0.1)  # view points start 1 m out
    assert 0.3 - 0.15 <= FIELD.object_distance_at(4.5, 2.0) <= 0.3 + 0.05
