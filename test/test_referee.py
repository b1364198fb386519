"""The sim bridge's core (esc.sim.referee): /cmd_vel checks, episodes, manual resets, metering."""

from __future__ import annotations

import math
from collections.abc import Iterator

import numpy as np
import pytest

from esc.sim.config import SimConfig
from esc.sim.episodes import load_split
from esc.sim.referee import (
    Referee,
    cmd_vel_refusal,
    command_hold_steps,
    is_standstill,
)

EPISODES = {e.episode_id: e for e in load_split("smoke")}  # houses 900 and 901 (small)
ZERO = (0.0, 0.0, 0.0)
NOT_ON_FLOOR = "start pose is not on the house's navigable floor"


def test_a_sane_cmd_vel_is_taken() -> None:
    assert cmd_vel_refusal((0.5, 0.0, 0.0), (0.0, 0.0, -1.0)) is None
    assert cmd_vel_refusal((-100.0, 0.0, 0.0), (0.0, 0.0, 100.0)) is None  # the limits
    assert cmd_vel_refusal((0.0, 500.0, 0.0), (500.0, 0.0, 0.0)) is None  # not limited


@pytest.mark.parametrize("linear, angular", [
    ((math.nan, 0.0, 0.0), ZERO), ((0.0, 0.0, math.inf), ZERO),
    (ZERO, (-math.inf, 0.0, 0.0)), (ZERO, (0.0, 0.0, math.nan))])
def test_a_cmd_vel_with_nan_or_inf_is_refused(linear: tuple[float, float, float],
                                              angular: tuple[float, float, float]) -> None:
    assert cmd_vel_refusal(linear, angular) == "a /cmd_vel with NaN or inf"


def test_an_absurd_cmd_vel_is_refused_with_its_values() -> None:
    assert cmd_vel_refusal((1e6, 0.0, 0.0), ZERO) == \
        "an absurd /cmd_vel (linear.x=1e+06 m/s, angular.z=0 rad/s)"
    assert cmd_vel_refusal((0.5, 0.0, 0.0), (0.0, 0.0, -100.5)) == \
        "an absurd /cmd_vel (linear.x=0.5 m/s, angular.z=-100.5 rad/s)"


def test_only_an_all_zero_command_is_a_standstill() -> None:
    assert is_standstill(ZERO, ZERO)
    assert is_standstill((-0.0, 0.0, 0.0), ZERO)
    assert not is_standstill(ZERO, (0.0, 0.0, 1e-9))
    assert not is_standstill((0.0, 0.0, 0.1), ZERO)


@pytest.mark.parametrize("timeout_s, period_s, steps", [
    (0.1, 0.1, 1), (0.3, 0.1, 3), (0.14, 0.02, 7), (0.25, 0.1, 3), (0.0, 0.1, 1), (0.05, 0.1, 1)])
def test_a_command_lasts_its_timeout_in_whole_steps(timeout_s: float, period_s: float,
                                                    steps: int) -> None:
    assert command_hold_steps(timeout_s, period_s) == steps  # 0.14 / 0.02 is 7.000000000000001


class _Counter:
    def __init__(self) -> None:
        self.n = 0

    def __call__(self) -> None:
        self.n += 1


@pytest.fixture
def referee() -> Iterator[Referee]:
    """A referee in house 900 (the smoke split's first house), 64x48, episodes of 3 steps."""
    r = Referee(SimConfig(house_seed=900, image_width=64, image_height=48, max_steps=3))
    yield r
    r.close()


def test_an_episode_starts_at_its_start_with_a_new_meter(referee: Referee) -> None:
    ep = EPISODES["900-0"]
    referee.choose_frontier(1.0, 1.0)
    assert referee.start_episode("smoke", "900-0") == \
        (True, f"episode 900-0: find a chair (d0 {ep.d0_m:.2f} m)")
    assert referee.episode == ep and referee.running and not referee.ended
    assert referee.world.pose == pytest.approx(ep.start)
    assert referee.frontier is None  # the last episode's frontier is forgotten
    chairs = {i for i, inst in referee.world.instances.items() if inst.category == "chair"}
    assert referee.goal_ids and referee.goal_ids <= chairs


def test_an_unknown_episode_or_split_is_refused_and_changes_nothing(referee: Referee) -> None:
    assert referee.start_episode("smoke", "900-0")[0]
    episode, meter = referee.episode, referee.meter
    assert referee.start_episode("smoke", "no-such") == \
        (False, "split 'smoke' has no episode 'no-such'")
    ok, message = referee.start_episode("no-such-split", "900-0")
    assert not ok and "no episode file for split 'no-such-split'" in message
    assert (referee.episode, referee.meter) == (episode, meter) and referee.running


def test_the_world_is_rebuilt_only_for_another_house() -> None:
    built = _Counter()
    r = Referee(SimConfig(house_seed=900, image_width=64, image_height=48), on_new_house=built)
    try:
        assert r.start_episode("smoke", "900-1")[0] and built.n == 0
        assert r.start_episode("smoke", "901-0")[0] and built.n == 1
        assert r.world.house.seed == 901
        assert r.world.pose == pytest.approx(EPISODES["901-0"].start)
        assert r.start_episode("smoke", "901-1")[0] and built.n == 1
    finally:
        r.close()


@pytest.mark.parametrize("seed, x, y, yaw, reason", [
    (900, math.nan, 1.0, 0.0, "start pose is not finite"),
    (900, 1.0, 1.0, math.inf, "start pose is not finite"),
    (-1, 1.0, 1.0, 0.0, "house seed must be >= 0, got -1"),
    (7, 1e308, 0.0, 0.0, "start pose beyond 1e+06 m"),  # found by esc bench fuzz
    (900, 1.0, 1.0, 2e6, "start pose beyond 1e+06 m"),
    (7, 500.0, 0.0, 0.0, NOT_ON_FLOOR),  # another house, off its floor: not rebuilt
    (900, -3.0, -3.0, 0.0, NOT_ON_FLOOR),
])
def test_a_refused_reset_leaves_the_running_episode_untouched(
        referee: Referee, seed: int, x: float, y: float, yaw: float, reason: str) -> None:
    assert referee.start_episode("smoke", "900-0")[0]
    world, episode, meter = referee.world, referee.episode, referee.meter
    ok, message = referee.place(seed, x, y, yaw)
    assert not ok and message.startswith(reason)
    assert referee.world is world and world.house.seed == 900
    assert (referee.episode, referee.meter) == (episode, meter) and referee.running
    assert world.pose == pytest.approx(EPISODES["900-0"].start)


def test_a_start_on_a_wall_is_refused_as_off_the_floor(referee: Referee) -> None:
    x, y, _ = referee.world.house.walls[0].center
    assert not referee.navigable(900, x, y)
    ok, message = referee.place(900, x, y, 0.0)
    assert not ok
    assert message == (NOT_ON_FLOOR + " (outside it, or too close to a wall or furniture)")


def test_a_manual_reset_places_the_robot_and_ends_the_episode(referee: Referee) -> None:
    assert referee.start_episode("smoke", "900-0")[0]
    x, y, _ = EPISODES["900-1"].start
    assert referee.navigable(900, x, y)
    assert referee.place(900, x, y, 1.0) == (True, f"robot placed at ({x:.2f}, {y:.2f}, 1.00)")
    assert referee.world.pose == (x, y, 1.0)
    assert referee.episode is None and referee.meter is None
    assert not referee.running and not referee.ended
    assert referee.stop() is None  # no episode to stop


def test_a_manual_reset_in_another_house_rebuilds_the_world() -> None:
    built = _Counter()
    r = Referee(SimConfig(house_seed=900, image_width=64, image_height=48), on_new_house=built)
    try:
        x, y, yaw = EPISODES["901-0"].start
        assert r.navigable(901, x, y)
        assert r.place(901, x, y, yaw)[0]
        assert r.world.house.seed == 901 and built.n == 1
        assert r.world.pose == pytest.approx((x, y, yaw))
    finally:
        r.close()


def test_stop_ends_the_episode_with_the_meters_result(referee: Referee) -> None:
    assert referee.stop() is None
    assert referee.start_episode("smoke", "900-0")[0]
    assert referee.choose_frontier(2.0, 3.0)
    result = referee.stop()
    assert result is not None and referee.meter is not None
    assert result == referee.meter.result()
    assert result.stopped and result.steps == 1 and not result.success  # d0 10.4 m away
    assert result.spl == 0.0 and len(result.frontier_distances_m) == 1
    assert referee.ended and not referee.running
    assert referee.stop() is None  # once
    assert referee.observe(np.zeros((48, 64), np.int32)) is None


def test_the_step_budget_ends_the_episode(referee: Referee) -> None:
    assert referee.observe(np.zeros((48, 64), np.int32)) is None  # no episode: no metering
    assert referee.start_episode("smoke", "900-0")[0]
    frame = np.zeros((48, 64), np.int32)
    frame[:, :8] = next(iter(referee.goal_ids))  # 1/8 of the frame shows a chair
    assert referee.observe(np.zeros((48, 64), np.int32)) is None
    assert referee.observe(frame) is None
    result = referee.observe(np.zeros((48, 64), np.int32))  # the third of max_steps 3
    assert result is not None
    assert result.steps == 3 and not result.stopped and not result.success
    assert result.goal_ever_in_view
    assert referee.ended and not referee.running
    assert referee.observe(frame) is None and referee.stop() is None


def test_no_goal_in_view_is_metered_as_such(referee: Referee) -> None:
    assert referee.start_episode("smoke", "900-0")[0]
    for _ in range(2):
        assert referee.observe(np.zeros((48, 64), np.int32)) is None
    result = referee.observe(np.zeros((48, 64), np.int32))
    assert result is not None and not result.goal_ever_in_view


@pytest.mark.parametrize("x, y", [(math.nan, 0.0), (0.0, math.inf), (2e6, 0.0), (0.0, -1.5e6)])
def test_a_bad_frontier_is_ignored(referee: Referee, x: float, y: float) -> None:
    assert referee.choose_frontier(1.0, -2.0)
    assert not referee.choose_frontier(x, y)
    assert referee.frontier == (1.0, -2.0)
