"""One ObjectNav episode in-process: the same core the ROS graph runs, without the transport.

Per step, as the nodes do: render (sim bridge) → ground the prompts (perception's ``sim``
backend) → integrate depth and fuse detections (mapping) → quantise the maps as their
messages do (:mod:`esc.planner.view`) → one action of the policy (planner) → step the world.
The episode metrics are Habitat's (:mod:`esc.sim.metrics`).
"""

from __future__ import annotations

import dataclasses
import time
from dataclasses import dataclass, field
from functools import partial
from typing import TYPE_CHECKING, Any

import numpy as np
import numpy.typing as npt

from esc.config import fields_of
from esc.eval.failures import classify, hypothesis_records
from esc.eval.record import EpisodeRecord
from esc.eval.rows import Row, parse_row
from esc.eval.scenes import FrameMaker, mapping_for_sim
from esc.mapping.config import MappingConfig
from esc.mapping.frontiers import Frontier
from esc.mapping.mapper import Mapper, camera_pose
from esc.mapping.semantic import SemanticMap, fuse_frame
from esc.perception.config import PerceptionConfig
from esc.perception.detection import detect_frame
from esc.perception.prompts import with_goal
from esc.perception.sim_detector import SimDetector, SimNoise, noise_level
from esc.planner.config import PlannerConfig
from esc.planner.outcome import StopReason
from esc.planner.policy import ChoiceHook, MapView, make_agent
from esc.planner.view import (
    far_goal_bearing,
    message_resolution,
    odometry_pose,
    quantised_frontiers,
    quantised_objects,
    quantised_rooms,
)
from esc.reasoning.backend import PRIORS
from esc.reasoning.config import ReasoningConfig
from esc.reasoning.controls import CONTROLS
from esc.reasoning.service import PriorService
from esc.sim.config import SimConfig
from esc.sim.episodes import Episode, check_episode
from esc.sim.generate import generate_house
from esc.sim.house import MAP_ORIGIN_M, House
from esc.sim.metrics import EpisodeMeter, StepInfo, goal_pixel_fraction
from esc.sim.world import World
from esc.text import PhraseEmbedder

if TYPE_CHECKING:
    from esc.planner.groundings import RoomLayer


@dataclass(frozen=True)
class EvalSettings:
    """What every episode of a run shares."""

    width: int = 320
    height: int = 240
    noise: SimNoise = field(default_factory=lambda: noise_level("paper"))
    reasoning: ReasoningConfig = field(default_factory=ReasoningConfig)
    planner: PlannerConfig = field(
        default_factory=lambda: PlannerConfig(action_space="discrete"))
    keep_trajectory: bool = True

    def record(self) -> dict[str, Any]:
        """What a results folder's run.json keeps of these settings (``esc eval`` refuses a
        folder or ledger of other settings). The prior backends' own settings
        (``reasoning.backends``) are kept flat, under the names they had as fields of
        :class:`ReasoningConfig` (:data:`RECORDED_AS`), so records made before they moved
        into the backends resume; another backend's settings are kept as ``<backend>.<field>``
        where they differ from its defaults."""
        out = dataclasses.asdict(dataclasses.replace(self, reasoning=ReasoningConfig()))
        r = self.reasoning
        reasoning: dict[str, Any] = {name: getattr(r, name) for name, *_ in
                                     fields_of(ReasoningConfig)}
        for entry in PRIORS.configured():
            assert entry.config is not None
            settings, default = PRIORS.settings(entry.name, r.backends), entry.config()
            for name, *_ in fields_of(entry.config):
                value = getattr(settings, name)
                key = RECORDED_AS.get(f"{entry.prefix}{name}")
                if key is not None:
                    reasoning[key] = value
                elif value != getattr(default, name):
                    reasoning[f"{entry.prefix}{name}"] = value
        out["reasoning"] = reasoning
        return out


# Prior backend settings -> their names in run.json: the ReasoningConfig fields they were
# until issue 22 (docs/records hold ledgers that continue).
RECORDED_AS = {"embedding.object_phrasing": "object_phrasing",
               "embedding.room_phrasing": "room_phrasing",
               "embedding.centred": "embedding_centred",
               "chat.base_url": "chat_base_url", "chat.api_key_env": "chat_api_key_env",
               "chat.timeout_s": "chat_timeout_s", "chat.retries": "chat_retries"}


def _frontiers(mapper: Mapper, xy: tuple[float, float]) -> list[Frontier]:
    return quantised_frontiers(mapper.frontiers(xy))


RENDER_CACHE_FRAMES = 1000  # about 0.85 GB at 320x240 (RGB, depth, ids)

# The order in which an episode's rows run in one worker: rows that tend to drive the same
# poses next to each other, so the world's frame cache serves them (esc@uniform drives as GoW
# does). Results do not depend on it; rows not listed run last, in their given order.
CACHE_FRIENDLY_ORDER = ("gow", "esc@uniform", "esc@constant", "esc", "esc-object", "esc-room",
                        "esc@shuffled", "esc@oracle", "esc+truth-rooms@oracle",
                        "esc+truth-rooms", "esc-object@oracle", "esc-room@oracle",
                        "esc@oracle-weights", "esc@oracle-soft", "random-frontier")


def cache_friendly(methods: list[str]) -> list[str]:
    """``methods`` in :data:`CACHE_FRIENDLY_ORDER` (a stable sort)."""
    rank = {m: i for i, m in enumerate(CACHE_FRIENDLY_ORDER)}
    return sorted(methods, key=lambda m: rank.get(m, len(rank)))


def rcfg_rooms(reasoning: ReasoningConfig) -> tuple[str, ...]:
    """The room labels the prior scores (the room prompt)."""
    return tuple(with_goal(reasoning.room_candidates, ""))


class TruthRooms:
    """The ``+truth-rooms`` diagnostic's room layer: on the semantic map's grid, each cell's
    true room type (by the room rectangle its centre lies in; hallways and types outside the
    prompt are no room), shown only where the robot has mapped the cell."""

    def __init__(self, house: House, semantic: SemanticMap, labels: tuple[str, ...]) -> None:
        from esc.gridcells import GridGeometry
        from esc.planner.groundings import RoomLayer

        geo = GridGeometry(semantic.origin, semantic.resolution_m, semantic.room_ids.shape)
        ii, jj = np.indices(semantic.room_ids.shape)
        xs, ys = geo.centres(ii, jj)
        ids = np.zeros(semantic.room_ids.shape, np.uint8)
        for r in house.rooms:
            if r.type not in labels:
                continue
            x0, y0, x1, y1 = r.rect
            ids[(xs >= x0) & (xs <= x1) & (ys >= y0) & (ys <= y1)] = labels.index(r.type) + 1
        self.ids, self.labels = ids, labels
        self._layer = RoomLayer
        self.resolution = message_resolution(semantic.resolution_m)
        self.origin = semantic.origin

    def seen(self, grid: npt.NDArray[np.integer]) -> RoomLayer:
        """The layer on the cells ``grid`` (the navigation map) knows."""
        from esc.mapping.grid import UNKNOWN

        ids = np.where(grid != UNKNOWN, self.ids, 0).astype(np.uint8)
        return self._layer(ids, (ids > 0).astype(np.float32), self.labels, self.resolution,
                           self.origin)


class InprocRunner:
    """Runs episodes in this process; keeps one world per house and the models loaded.

    :param fast: reuse exact results between steps and rows: the world's frames by camera
        pose (:data:`RENDER_CACHE_FRAMES`) and the planner's driving field while its
        obstacles and target stay the same. False: everything computed afresh (the reference
        of ``esc bench eval``); the trajectories are the same either way.
    """

    def __init__(self, settings: EvalSettings, fast: bool = True) -> None:
        self.settings = settings
        self.fast = fast
        self.embedder = PhraseEmbedder()
        self.detector = SimDetector(self.embedder, settings.noise)
        self.priors = PriorService(settings.reasoning)
        self._row_priors: dict[str, PriorService] = {}
        self._world: World | None = None

    def _priors_for(self, row: Row) -> PriorService:
        """The run's prior service, or the row's own backend's (``esc@oracle``)."""
        if row.prior is None:
            return self.priors
        if row.prior not in self._row_priors:
            run = self.settings.reasoning
            if row.prior in CONTROLS:  # esc@shuffled: the run prior's scores, permuted
                cfg = dataclasses.replace(run, backend=row.prior, control_of=run.backend)
            else:
                cfg = dataclasses.replace(run, backend=row.prior, model="")
            self._row_priors[row.prior] = PriorService(cfg)
        return self._row_priors[row.prior]

    def close(self) -> None:
        """Release the simulator."""
        if self._world is not None:
            self._world.close()
            self._world = None

    def _world_for(self, seed: int, profile: str = "small") -> World:
        if self._world is None or (self._world.house.seed, self._world.house.profile) != (
                seed, profile):
            self.close()
            s = self.settings
            self._world = World(SimConfig(house_seed=seed, house_profile=profile,
                                          image_width=s.width, image_height=s.height),
                                generate_house(seed, profile=profile),
                                render_cache_frames=RENDER_CACHE_FRAMES if self.fast else 0)
        return self._world

    def run(self, ep: Episode, method: str, split: str = "",
            on_choice: ChoiceHook | None = None) -> dict[str, Any]:
        """Run one episode with ``method`` (a row, ``METHOD[@PRIOR]``: :mod:`esc.eval.rows`);
        return its record (:class:`esc.eval.record.EpisodeRecord`). ``on_choice``: the agent's hook
        before each frontier choice (:attr:`~esc.planner.policy.Agent.on_choice`)."""
        t0 = time.perf_counter()
        s = self.settings
        row = parse_row(method)
        priors = self._priors_for(row)
        world = self._world_for(ep.house_seed, ep.house_profile)
        house: House = world.house
        world.place(ep.start)
        goal_field = check_episode(ep, house, world.nav)
        meter = EpisodeMeter(goal_field, ep.d0_m, ep.start[:2], s.planner.max_steps)
        ox, oy = MAP_ORIGIN_M[ep.house_profile]
        mcfg = mapping_for_sim(MappingConfig(origin_x_m=ox, origin_y_m=oy), world.config)
        mapper = Mapper(mcfg)
        semantic = SemanticMap((mcfg.cells, mcfg.cells), mcfg.resolution_m,
                               (mcfg.origin_x_m, mcfg.origin_y_m),
                               floor_band_m=mcfg.floor_band_m)
        truth = TruthRooms(house, semantic, rcfg_rooms(s.reasoning)) if row.truth_rooms \
            else None
        goal = ep.goal
        pcfg = PerceptionConfig()  # the node's defaults: prompts and threshold
        rcfg = s.reasoning
        objects = with_goal(pcfg.object_prompt, goal)
        rooms_prompt = with_goal(pcfg.room_prompt, "")
        obj_prior = priors.table(goal, list(with_goal(rcfg.object_candidates, "")),
                                      "object")
        room_prior = priors.table(goal, list(with_goal(rcfg.room_candidates, "")), "room")
        agent = make_agent(dataclasses.replace(s.planner, method=row.method), goal,
                           dict(zip(obj_prior.candidates, obj_prior.scores, strict=True)),
                           dict(zip(room_prior.candidates, room_prior.scores, strict=True)),
                           odometry_pose(ep.start), counterfactual=True)
        agent.reuse_field = self.fast
        agent.on_choice = on_choice
        frame_of = FrameMaker(world)
        goal_ids = {i.id for i in world.instances.values() if i.category == goal}
        k = world.intrinsics
        trajectory: list[list[float]] = []
        reason = ""
        step = 0
        chosen: tuple[float, float] | None = None
        rgb, depth, ids = world.render()
        # As the bridge does: the meter takes each step's new position and new frame.
        while not meter.done:
            pose = odometry_pose(world.pose)  # as mapping and the planner read it from /odom
            trajectory.append([round(pose[0], 4), round(pose[1], 4), round(pose[2], 4)])
            # The bridge's stamp of this frame (the detector's per-frame noise is seeded by it).
            stamp_ns = round(step * world.config.step_period_s * 1e9)
            frame = frame_of(ids, depth, stamp_ns)
            # As perception_node and mapping_node do it (the same functions).
            dets_o, dets_r = detect_frame(self.detector, rgb, objects, rooms_prompt, frame,
                                          pcfg.threshold)
            # The camera's pose as TF gives it: the mount, tilted by any LOOK action.
            cam = camera_pose(dataclasses.replace(
                mcfg, camera_pitch_deg=world.mount().pitch_deg), pose)
            mapper.update(depth, k, pose, map_T_camera=cam)
            fuse_frame(semantic, dets_o, dets_r, depth, k, cam, mcfg.depth_max_m)
            grid = mapper.grid()
            rooms_layer = (truth.seen(grid) if truth is not None else
                           quantised_rooms(semantic))
            view = MapView(grid, message_resolution(mcfg.resolution_m),
                           (mcfg.origin_x_m, mcfg.origin_y_m),
                           partial(_frontiers, mapper, pose[:2]),
                           quantised_objects(semantic), rooms_layer, mapper.sight_blocked())
            bearing = far_goal_bearing(dets_o, goal, k.fx, k.cx)
            action = agent.step(pose, view, bearing)
            if action.choice is not None:
                chosen = (action.choice.x, action.choice.y)
            if action.stop:
                reason = action.reason
                meter.update(StepInfo(pose[0], pose[1], stopped=True, chosen_frontier=chosen))
                break
            if action.discrete is not None and s.planner.action_space == "discrete":
                world.act(action.discrete)  # as the bridge executes /esc/action
            else:
                # Through a Twist as the planner sends it and the bridge reads it (bit for bit).
                dt = s.planner.control_period_s
                sim_dt = world.config.step_period_s
                world.step(float(action.forward_m / dt) * sim_dt,
                           float(action.turn_rad / dt) * sim_dt)
            rgb, depth, ids = world.render()
            x, y, _ = world.pose
            meter.update(StepInfo(x, y, goal_pixels_fraction=goal_pixel_fraction(ids, goal_ids),
                                  chosen_frontier=chosen))
            step += 1
        hypotheses = None
        if agent.approach is not None:
            agent.approach.finish(agent.state.steps)
            hypotheses = hypothesis_records(agent.approach.tracker, house, goal)
        rec = EpisodeRecord(
            ep.episode_id, split, method, ep.house_seed, ep.house_profile, goal,
            meter.result(), agent.state.goal_detected,
            list(agent.state.goal_xy) if agent.state.goal_xy else None,
            StopReason(reason) if reason else StopReason.STEP_BUDGET,
            chosen_frontiers=[c.as_dict() for c in agent.choices],
            trajectory=trajectory if s.keep_trajectory else [],
            # A timing, not a result (reruns differ).
            wall_s=round(time.perf_counter() - t0, 3),
            action_space=s.planner.action_space, solver=s.planner.solver,
            prior=row.prior or s.reasoning.backend, collisions=world.collisions,
            # ESC rows: 1 where a uniform prior would have chosen another frontier from the
            # same groundings (how often commonsense decides; esc paper table2).
            prior_changed_choice=[int(c.uniform_index != c.index) for c in agent.choices
                                  if c.uniform_index is not None],
            # Each frontier choice's grounding + PSL inference, ms (esc paper table5).
            solve_ms=[round(c.solve_ms, 3) for c in agent.choices], hypotheses=hypotheses,
            goal_first_step=agent.state.goal_first_step)
        out = rec.as_dict()
        out["failure"] = rec.failure = classify(out, house)
        return out
