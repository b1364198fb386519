"""The benchmark's referee and the simulator's command checks (ROS-free; the sim bridge's core).

:class:`Referee` owns the :class:`~esc.sim.world.World` (rebuilt per house seed and profile),
the running :class:`~esc.sim.episodes.Episode` and its
:class:`~esc.sim.metrics.EpisodeMeter`: it starts benchmark episodes, places the robot for a
manual reset (refusing a bad start before anything changes), meters each step and ends the
episode on STOP or when the step budget is spent. :func:`cmd_vel_refusal` and
:func:`is_standstill` check a ``/cmd_vel`` command's values. ``sim_bridge_node`` calls these
and publishes. Positions are metres and headings radians in ``map`` (the house's frame; the
simulator's ``odom`` is the same).
"""

from __future__ import annotations

import math
from collections.abc import Callable

import numpy as np
import numpy.typing as npt

from esc.decode import MAX_COORD_M
from esc.sim.config import SimConfig
from esc.sim.episodes import Episode, EpisodeError, check_episode, load_split, with_goal
from esc.sim.generate import generate_house
from esc.sim.metrics import EpisodeMeter, EpisodeResult, StepInfo, goal_pixel_fraction
from esc.sim.navgrid import NavGrid
from esc.sim.world import World

# Commands beyond these are refused as absurd (the step clips sane ones to its limits).
ABSURD_LINEAR_MPS = 100.0
ABSURD_ANGULAR_RPS = 100.0
# Slack when counting the control steps a command lasts (0.1 / 0.1 must be 1 step, not 2).
STEP_COUNT_EPS = 1e-9

Vec3 = tuple[float, float, float]


def cmd_vel_refusal(linear: Vec3, angular: Vec3) -> str | None:
    """Why a ``/cmd_vel`` command is refused, or None for one the robot may execute.

    :param linear: ``(x, y, z)`` velocity in ``base_link``, m/s.
    :param angular: ``(x, y, z)`` angular velocity in ``base_link``, rad/s.
    :return: the refused command in words (``"a /cmd_vel with NaN or inf"``, ``"an absurd
        /cmd_vel (...)"``), or None.
    """
    if not all(math.isfinite(v) for v in (*linear, *angular)):
        return "a /cmd_vel with NaN or inf"
    if abs(linear[0]) > ABSURD_LINEAR_MPS or abs(angular[2]) > ABSURD_ANGULAR_RPS:
        return (f"an absurd /cmd_vel (linear.x={linear[0]:g} m/s, "
                f"angular.z={angular[2]:g} rad/s)")
    return None


def is_standstill(linear: Vec3, angular: Vec3) -> bool:
    """Whether a command is all zeros: a robot told to stand still (STOP), not a step."""
    return not any((*linear, *angular))


def command_hold_steps(cmd_timeout_s: float, step_period_s: float) -> int:
    """Control steps a realtime command lasts: ``cmd_timeout_s`` in steps of
    ``step_period_s`` (both s), rounded up, at least one."""
    return max(1, math.ceil(cmd_timeout_s / step_period_s - STEP_COUNT_EPS))


class Referee:
    """The simulated world and the benchmark episode running in it.

    :param config: the simulator's configuration (house, robot, ``max_steps``).
    :param on_new_house: called after the world is rebuilt for another house (the bridge
        publishes its instance table then).
    """

    def __init__(self, config: SimConfig, on_new_house: Callable[[], None] | None = None
                 ) -> None:
        self.config = config
        self.world = World(config)
        self.episode: Episode | None = None
        self.meter: EpisodeMeter | None = None
        self.goal_ids: set[int] = set()  # instance ids of the episode's goal objects
        self.frontier: tuple[float, float] | None = None  # last chosen, (x, y) m in map
        self._on_new_house = on_new_house

    @property
    def running(self) -> bool:
        """An episode is being metered (started, not yet stopped or out of steps)."""
        return self.meter is not None and not self.meter.done

    @property
    def ended(self) -> bool:
        """An episode ran and is over (stopped or out of steps), with no reset since."""
        return self.meter is not None and self.meter.done

    def choose_frontier(self, x: float, y: float) -> bool:
        """Record the agent's chosen frontier ``(x, y)`` (m, map) for the next steps' metrics.

        :return: False, recording nothing, for a point not finite or beyond ``MAX_COORD_M``.
        """
        if not all(math.isfinite(v) and abs(v) <= MAX_COORD_M for v in (x, y)):
            return False
        self.frontier = (x, y)
        return True

    def _rebuild(self, seed: int, profile: str | None = None) -> None:
        """The world of house ``seed`` (``profile``, the configured one when None), rebuilt
        only when it is another house."""
        profile = profile or self.config.house_profile
        if (seed, profile) != (self.world.house.seed, self.world.house.profile):
            self.world.close()
            self.world = World(self.config, generate_house(seed, profile=profile))
            if self._on_new_house is not None:
                self._on_new_house()

    def start_episode(self, split: str, episode_id: str, goal: str = "") -> tuple[bool, str]:
        """Start episode ``episode_id`` of ``split``: its house, its start pose, a new meter.

        ``goal`` (non-empty, not the episode's own): the same house and start with another
        goal, episode ``<id>:<goal>``, its d0 the geodesic distance from the start to that
        goal's view points (:func:`esc.sim.episodes.with_goal`).

        :return: ``(True, "episode ...: find a <goal> (d0 ... m)")``, or ``(False, reason)``
            for an unknown split or episode or one this generator cannot run (the running
            episode then stays, though the world may be rebuilt for the episode's house).
        """
        try:
            ep = next((e for e in load_split(split) if e.episode_id == episode_id), None)
            if ep is None:
                return False, f"split {split!r} has no episode {episode_id!r}"
            self._rebuild(ep.house_seed, ep.house_profile)
            if goal and goal != ep.goal:
                ep = with_goal(ep, goal, self.world.house, self.world.nav)
            field = check_episode(ep, self.world.house, self.world.nav)
        except EpisodeError as exc:
            return False, str(exc)
        self.world.place(ep.start)
        self.episode = ep
        self.meter = EpisodeMeter(field, ep.d0_m, ep.start[:2], self.config.max_steps)
        self.goal_ids = field.instance_ids
        self.frontier = None
        return True, f"episode {ep.episode_id}: find a {ep.goal} (d0 {ep.d0_m:.2f} m)"

    def navigable(self, seed: int, x: float, y: float) -> bool:
        """Whether the robot may stand at ``(x, y)`` (m, map) in the house of ``seed`` (the
        configured profile), without rebuilding the world."""
        if (seed, self.config.house_profile) == (self.world.house.seed,
                                                 self.world.house.profile):
            return self.world.nav.is_navigable(x, y)
        nav = NavGrid.from_house(generate_house(seed, profile=self.config.house_profile),
                                 robot_radius=self.config.robot_radius_m)
        return nav.is_navigable(x, y)

    def place(self, seed: int, x: float, y: float, yaw: float) -> tuple[bool, str]:
        """A manual reset: the robot at ``(x, y, yaw)`` (m, m, rad; map) in the house of
        ``seed`` (the configured profile), with no episode.

        The start is checked before anything changes (finite, ``seed >= 0``, within
        ``MAX_COORD_M``, on the house's navigable floor), so such a refusal leaves the world
        and the running episode as they were. A start that collides is refused after the
        world is rebuilt for ``seed``.

        :return: ``(True, "robot placed at (x, y, yaw)")`` or ``(False, reason)``.
        """
        pose = (x, y, yaw)
        if not all(math.isfinite(v) for v in pose):
            return False, "start pose is not finite"
        if seed < 0:
            return False, f"house seed must be >= 0, got {seed}"
        if not all(abs(v) <= MAX_COORD_M for v in pose):
            return False, f"start pose beyond {MAX_COORD_M:g} m"
        if not self.navigable(seed, x, y):
            return False, ("start pose is not on the house's navigable floor (outside it, or "
                           "too close to a wall or furniture)")
        self._rebuild(seed)
        if self.world.collides(x, y):
            return False, "start pose collides with the house"
        self.world.place(pose)
        self.episode, self.meter = None, None
        return True, f"robot placed at ({x:.2f}, {y:.2f}, {yaw:.2f})"

    def stop(self) -> EpisodeResult | None:
        """The agent's STOP: the last step of the running episode, at the robot's pose.

        :return: the episode's result, or None when no episode is running.
        """
        if not self.running:
            return None
        assert self.meter is not None  # running
        x, y, _ = self.world.pose
        self.meter.update(StepInfo(x, y, stopped=True, chosen_frontier=self.frontier))
        return self.meter.result()

    def observe(self, instances: npt.NDArray[np.int32]) -> EpisodeResult | None:
        """Meter one step of the running episode at the robot's pose, with the semantic
        sensor's instance ids of its frame (for whether a goal is in view).

        :return: the episode's result when this step ended it (its ``max_steps`` spent), else
            None (also when no episode is running).
        """
        if not self.running:
            return None
        assert self.meter is not None  # running
        x, y, _ = self.world.pose
        self.meter.update(StepInfo(x, y, goal_pixels_fraction=goal_pixel_fraction(
            instances, self.goal_ids), chosen_frontier=self.frontier))
        return self.meter.result() if self.meter.done else None

    def close(self) -> None:
        """Close the PyBullet client."""
        self.world.close()
