"""planner_node's input bookkeeping (esc.planner.inputs) and prior tables (esc.planner.priors),
on literal stamps.

Stamps are integer nanoseconds; ``now_ns`` is the node clock. A second is 10**9.
"""

from __future__ import annotations

import math

import pytest

from esc.actions import velocity_command
from esc.planner.inputs import (
    KEEP,
    MAPS,
    NO_FRONTIER_MAPS,
    Check,
    PlannerInputs,
)
from esc.planner.outcome import StopReason
from esc.planner.priors import PriorTables
from esc.sync import CLOCK_BACK_TOLERANCE_NS, pose_jump

S = 1_000_000_000


def _maps(inputs: PlannerInputs, stamp: int, now_ns: int = 0,
          streams: tuple[str, ...] = MAPS) -> None:
    for stream in streams:
        inputs.put_map(stream, stamp, f"{stream}@{stamp}", now_ns)


def _live() -> PlannerInputs:
    return PlannerInputs(lockstep=False, odom_timeout_s=1.0, maps_timeout_s=2.0)


def _lockstep() -> PlannerInputs:
    return PlannerInputs(lockstep=True, odom_timeout_s=1.0, maps_timeout_s=2.0)


# -- lockstep ------------------------------------------------------------------------------
def test_lockstep_answers_an_observation_once_its_odometry_and_three_maps_are_here() -> None:
    inputs = _lockstep()
    _maps(inputs, 10, streams=("map", "semantic"))
    inputs.put_odom(10, now_ns=0, pose=(1.0, 2.0, 0.5))
    assert inputs.lockstep_next() is None  # the frontiers of 10 are on their way
    inputs.put_map("frontiers", 10, "frontiers@10", 0)
    assert inputs.lockstep_next() == (10, {"odom": (1.0, 2.0, 0.5), "map": "map@10",
                                           "semantic": "semantic@10",
                                           "frontiers": "frontiers@10"})
    assert inputs.lockstep_done(10, answered=True, bad_maps=False)
    assert inputs.answered == 10 and inputs.lockstep_next() is None
    assert inputs.maps_at == -1  # lockstep keeps no map age: it never goes stale


def test_lockstep_answers_every_observation_oldest_first() -> None:
    inputs = _lockstep()
    for stamp in (30, 10, 20):  # a replayed bag may deliver several before one is answered
        _maps(inputs, stamp)
        inputs.put_odom(stamp, now_ns=0, pose=(0.0, 0.0, 0.0))
    order = []
    while (obs := inputs.lockstep_next()) is not None:
        order.append(obs[0])
        assert inputs.lockstep_done(obs[0], answered=True, bad_maps=False)
    assert order == [10, 20, 30]
    assert inputs.drops.counts() == {}  # nothing skipped


def test_lockstep_keeps_an_unanswered_observation_for_a_new_try() -> None:
    inputs = _lockstep()
    _maps(inputs, 10)
    inputs.put_odom(10, now_ns=0, pose=(0.0, 0.0, 0.0))
    # Waiting for the priors: not answered, it stays.
    assert not inputs.lockstep_done(10, answered=False, bad_maps=False)
    assert inputs.lockstep_next() is not None and inputs.answered == -1
    # Inconsistent maps on the newest observation: it stays too (a re-sent frame).
    assert not inputs.lockstep_done(10, answered=False, bad_maps=True)
    assert inputs.lockstep_next() is not None
    # Inconsistent maps with a newer complete observation waiting: skipped.
    _maps(inputs, 20)
    inputs.put_odom(20, now_ns=0, pose=(0.0, 0.0, 0.0))
    assert inputs.lockstep_done(10, answered=False, bad_maps=True)
    assert inputs.answered == 10
    assert inputs.lockstep_next() == (20, {"odom": (0.0, 0.0, 0.0), "map": "map@20",
                                           "semantic": "semantic@20",
                                           "frontiers": "frontiers@20"})


def test_lockstep_drops_a_frame_sent_again_after_it_was_answered() -> None:
    inputs = _lockstep()
    _maps(inputs, 10)
    inputs.put_odom(10, now_ns=0, pose=(0.0, 0.0, 0.0))
    assert inputs.lockstep_done(10, answered=True, bad_maps=False)
    _maps(inputs, 10)
    assert inputs.drops.counts() == {"repeat": 3}
    assert inputs.lockstep_next() is None


def test_lockstep_never_confirms_a_missing_frontier() -> None:
    inputs = _lockstep()
    assert not inputs.unconfirmed_no_frontier(StopReason.NO_FRONTIER, 10)
    assert inputs.no_frontier_maps == set()


# -- live ----------------------------------------------------------------------------------
def test_live_waits_until_both_inputs_have_come() -> None:
    inputs = _live()
    assert inputs.check(now_ns=5 * S) == Check(("/odom", "/esc/map"), started=False)
    inputs.put_odom(1, now_ns=5 * S)
    assert inputs.check(now_ns=5 * S) == Check(("/esc/map",), started=False)
    assert inputs.stale == ()  # not started: waiting, not stale
    _maps(inputs, 1, now_ns=5 * S)
    assert inputs.check(now_ns=5 * S) == Check((), started=True)


def test_live_maps_age_from_the_node_clock_when_the_last_of_the_three_comes() -> None:
    inputs = _live()
    _maps(inputs, 10, now_ns=3 * S, streams=("map", "semantic"))
    assert inputs.maps_at == -1
    inputs.put_map("frontiers", 10, "f", 4 * S)
    assert inputs.maps_at == 4 * S
    inputs.put_map("map", 20, "m", 5 * S)  # 20 is not complete: the age stays
    assert inputs.maps_at == 4 * S


def test_live_stale_inputs_are_said_once_and_their_return_once() -> None:
    inputs = _live()
    inputs.put_odom(1, now_ns=0)
    _maps(inputs, 1, now_ns=0)
    assert inputs.check(now_ns=S) == Check((), started=True)  # exactly the timeout: fresh
    assert inputs.stale_inputs(S + 1) == ("/odom",)
    assert inputs.check(now_ns=S + 1) == Check(("/odom",), True, newly_stale=True)
    assert inputs.stale == ("/odom",)
    assert inputs.check(now_ns=S + 2) == Check(("/odom",), True, newly_stale=False)
    assert inputs.check(now_ns=3 * S) == Check(("/odom", "/esc/map"), True, newly_stale=True)
    inputs.put_odom(2, now_ns=3 * S)
    _maps(inputs, 2, now_ns=3 * S)
    assert inputs.check(now_ns=3 * S) == Check((), True, back=("/odom", "/esc/map"))
    assert inputs.check(now_ns=3 * S) == Check((), True)
    inputs.check(now_ns=9 * S)
    inputs.idle()  # no search: nothing is stale
    assert inputs.stale == ()


def test_live_decides_on_the_newest_maps_and_never_twice_on_one_pose() -> None:
    inputs = _live()
    inputs.put_frame(20, arrived_s=7.5)
    inputs.put_frame(20, arrived_s=9.0)  # a re-sent frame keeps its first arrival
    _maps(inputs, 10)
    _maps(inputs, 20)
    assert inputs.live_next(have_pose=False) is None
    inputs.put_odom(5, now_ns=0)
    stamp, parts, arrived = inputs.live_next(have_pose=True) or (0, {}, None)
    assert (stamp, parts["frontiers"], arrived) == (20, "frontiers@20", 7.5)
    inputs.decided(20)
    assert inputs.live_next(have_pose=True) is None
    assert inputs.drops.counts() == {"no_new_pose": 1}
    inputs.put_odom(6, now_ns=0)
    # The same maps with a new pose: decided again, with no latency sample.
    assert inputs.live_next(have_pose=True) == (20, {"map": "map@20", "semantic": "semantic@20",
                                                      "frontiers": "frontiers@20"}, None)


def test_live_confirms_no_reachable_frontier_on_three_different_maps() -> None:
    inputs = _live()
    assert NO_FRONTIER_MAPS == 3
    assert not inputs.unconfirmed_no_frontier(StopReason.AT_GOAL, 10)  # other stops: at once
    assert inputs.unconfirmed_no_frontier(StopReason.NO_FRONTIER, 10)
    assert inputs.unconfirmed_no_frontier(StopReason.NO_FRONTIER, 10)  # the same map again
    assert inputs.unconfirmed_no_frontier(StopReason.NO_FRONTIER, 20)
    assert not inputs.unconfirmed_no_frontier(StopReason.NO_FRONTIER, 30)
    inputs.restart_search()
    assert inputs.unconfirmed_no_frontier(StopReason.NO_FRONTIER, 40)


# -- detections, epochs, restarts ----------------------------------------------------------
def test_a_detection_array_gives_one_bearing_only() -> None:
    inputs = _live()
    assert inputs.unused_dets(None) is None
    inputs.put_dets(10, "d10")
    inputs.put_dets(20, "d20")
    assert inputs.unused_dets(10) == "d10"  # lockstep: the frame's own
    assert inputs.unused_dets(10) is None
    assert inputs.unused_dets(None) == "d20"  # live: the newest
    assert inputs.unused_dets(None) is None
    inputs.put_dets(15, "d15")
    assert inputs.unused_dets(15) is None  # older than one used
    assert inputs.unused_dets(30) is None  # not here


def test_detections_keep_the_last_few() -> None:
    inputs = _live()
    for stamp in range(KEEP + 1):
        inputs.put_dets(stamp, stamp)
    assert inputs.unused_dets(0) is None and inputs.unused_dets(1) == 1


def test_stamps_that_go_back_start_a_new_epoch() -> None:
    inputs = _live()
    inputs.put_frame(100 * S, arrived_s=1.0)
    assert inputs.epoch("odom", 100 * S) == "ok"
    assert inputs.epoch("maps", 99 * S) == "ok"  # maps lag odometry: no jump
    _maps(inputs, 99 * S, now_ns=7)
    inputs.put_dets(99 * S, "d")
    inputs.put_odom(100 * S, now_ns=7)
    assert inputs.epoch("odom", 100 * S - CLOCK_BACK_TOLERANCE_NS) == "ok"  # reordering
    assert inputs.epoch("odom", 5 * S) == "new_epoch"
    assert inputs.join.newest_complete() is None and inputs.maps_at == -1
    assert inputs.unused_dets(None) is None and 100 * S not in inputs.frames
    assert inputs.odom_at == 7 and inputs.pose_stamp == 100 * S  # the odometry's time stays
    assert inputs.epoch("maps", 99 * S) == "old"  # a map still from the old episode
    assert inputs.drops.counts() == {"old_epoch": 1}
    assert inputs.epoch("maps", 5 * S) == "ok"


def test_a_restart_forgets_what_was_decided() -> None:
    inputs = _lockstep()
    _maps(inputs, 10)
    inputs.put_odom(10, now_ns=3, pose=(0.0, 0.0, 0.0))
    inputs.put_dets(10, "d")
    assert inputs.lockstep_done(10, answered=True, bad_maps=False)
    assert inputs.unused_dets(10) == "d"
    inputs.decided(10)
    inputs.restart()
    assert (inputs.answered, inputs.used_dets, inputs.decided_on, inputs.decided_pose) == \
        (-1, -1, -1, -2)
    _maps(inputs, 10)  # the same stamp is taken again after a restart (a new goal)
    inputs.put_odom(10, now_ns=3, pose=(0.0, 0.0, 0.0))
    assert inputs.lockstep_next() is not None
    assert inputs.odom_at == 3


def test_a_waiting_line_is_said_when_it_changes() -> None:
    inputs = _live()
    assert inputs.new_waiting("waiting for /odom")
    assert not inputs.new_waiting("waiting for /odom")
    assert inputs.new_waiting("waiting for the prior tables of 'bed'")
    assert inputs.new_waiting("waiting for /odom")


@pytest.mark.parametrize(("before", "pose", "jump"), [
    (None, (5.0, 0.0, 0.0), None),
    ((0.0, 0.0, 0.0), (0.3, 0.4, 3.0), None),  # 0.5 m: not above the limit; yaw is ignored
    ((0.0, 0.0, 0.0), (0.6, 0.8, 0.0), 1.0),
])
def test_a_pose_jump_is_a_planar_distance_above_the_limit(
        before: tuple[float, float, float] | None, pose: tuple[float, float, float],
        jump: float | None) -> None:
    assert pose_jump(before, pose, max_jump_m=0.5) == (None if jump is None
                                                       else pytest.approx(jump))


# -- prior tables (esc.planner.priors) and the velocity of a step (esc.actions) -------------
def test_a_search_that_reads_priors_waits_for_both_tables_of_its_goal() -> None:
    tables = PriorTables()
    assert tables.missing("bed", "esc") and not tables.missing("bed", "gow")
    assert tables.scores("bed") == ({}, {})
    tables.put("object", "bed", {"pillow": 0.9})
    tables.put("room", "sofa", {"living room": 1.0})  # another goal's table
    assert tables.missing("bed", "esc")
    tables.put("room", "bed", {"bedroom": 1.0})  # the newest table of a kind wins
    assert not tables.missing("bed", "esc")
    assert tables.scores("bed") == ({"pillow": 0.9}, {"bedroom": 1.0})
    tables.put("object", "sofa", {"cushion": 0.8})
    tables.keep("sofa")  # a new goal: the bed's tables go
    assert tables.scores("bed") == ({}, {}) and tables.scores("sofa") == ({"cushion": 0.8}, {})


def test_a_continuous_step_is_a_velocity_clipped_to_the_limits() -> None:
    assert velocity_command(0.1, 0.2, 0.5, max_linear_mps=1.0, max_angular_dps=90.0) == \
        pytest.approx((0.2, 0.4))
    v, w = velocity_command(-2.0, -3.0, 0.5, max_linear_mps=1.0, max_angular_dps=90.0)
    assert (v, w) == (-1.0, -math.pi / 2)
