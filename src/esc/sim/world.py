"""A PyBullet world with a kinematic cylinder robot and an RGB-D camera on it.

Frames: the world frame is ``odom`` (= ``map`` in simulation), z up, metres; the robot pose is
``(x, y, yaw)`` of ``base_link`` in it, yaw counter-clockwise from +x in radians.

The scene is a generated :class:`esc.sim.house.House`; every PyBullet body maps to an instance
(object, or a room's floor or walls) with a category and a room, which is what the semantic
sensor reports per pixel.
"""

from __future__ import annotations

import logging
import math
import pkgutil
from collections import OrderedDict
from dataclasses import dataclass
from typing import Any, overload

import cv2
import numpy as np
import numpy.typing as npt
import pybullet as pb

from esc.actions import NavAction
from esc.frames import CameraMount, planar_T
from esc.sim.config import SimConfig
from esc.sim.generate import generate_house
from esc.sim.house import WALL_HEIGHT_M, House, Part
from esc.sim.navgrid import NavGrid

log = logging.getLogger(__name__)

FLOOR_ID_BASE = 1000  # instance id of room k's floor: 1000 + k
WALL_ID_BASE = 2000  # instance id of room k's walls: 2000 + k
PARKED = (0.0, 0.0, -50.0)  # where the robot's collision body waits between checks


@dataclass(frozen=True)
class Instance:
    """What the semantic sensor reports for an instance id."""

    id: int
    category: str
    room: str
    room_type: str


def _shape(client: int, part: Part) -> tuple[int, int]:
    rgba = (*part.rgb, 1.0)
    if part.shape == "cylinder":
        r, hz = part.half[0], part.half[2]
        col = pb.createCollisionShape(pb.GEOM_CYLINDER, radius=r, height=2 * hz,
                                      physicsClientId=client)
        vis = pb.createVisualShape(pb.GEOM_CYLINDER, radius=r, length=2 * hz, rgbaColor=rgba,
                                   physicsClientId=client)
    else:
        col = pb.createCollisionShape(pb.GEOM_BOX, halfExtents=part.half, physicsClientId=client)
        vis = pb.createVisualShape(pb.GEOM_BOX, halfExtents=part.half, rgbaColor=rgba,
                                   physicsClientId=client)
    return col, vis


class World:
    """The simulated robot in a static scene.

    :param config: robot, camera and stepping configuration.
    :param house: the house to build; ``generate_house(config.house_seed)`` when None.
    """

    def __init__(self, config: SimConfig, house: House | None = None,
                 render_cache_frames: int = 0) -> None:
        self.config = config
        # Frames by camera pose (evaluation: rows of one episode share their first steps and
        # often more); 0 turns the cache off. A frame is a pure function of the pose and the
        # tilt (the scene is static and the robot has no visual shape), so a hit is exact.
        self.render_cache_frames = render_cache_frames
        self._frames: OrderedDict[tuple[float, ...], tuple[npt.NDArray[Any], ...]] = \
            OrderedDict()
        self.render_hits = self.render_misses = 0
        self.intrinsics = config.intrinsics()
        self.house = house if house is not None else generate_house(
            config.house_seed, profile=config.house_profile)
        self.nav = NavGrid.from_house(self.house, robot_radius=config.robot_radius_m)
        self.client = pb.connect(pb.DIRECT)
        self.renderer = self._choose_renderer(config.renderer)
        self.instances: dict[int, Instance] = {}
        self._body_instance: dict[int, int] = {}
        self._obstacles: set[int] = set()
        self._build()
        self._lut = self._make_lut()
        self._robot = self._make_robot()
        self.pose = self.default_start()
        self.tilt_deg = 0.0  # LOOK_UP / LOOK_DOWN: tilt on top of the mount's, + looks down
        self.collisions = 0  # steps whose motion a wall or furniture cut short

    def place(self, pose: tuple[float, float, float]) -> None:
        """Put the robot at ``pose`` with the camera level on its mount (a new episode)."""
        self.pose = (float(pose[0]), float(pose[1]), float(pose[2]))
        self.tilt_deg = 0.0
        self.collisions = 0

    def mount(self) -> CameraMount:
        """The camera mount now: the configured one, tilted by the LOOK actions so far."""
        m = self.config.mount()
        return CameraMount(m.height_m, m.forward_m, m.pitch_deg + self.tilt_deg)

    def map_T_optical(self) -> npt.NDArray[np.float64]:
        """``map ← camera_color_optical_frame`` at the current pose and tilt."""
        t: npt.NDArray[np.float64] = planar_T(*self.pose) @ self.mount().base_T_optical()
        return t

    def _add(self, part: Part, instance: int, obstacle: bool) -> None:
        col, vis = _shape(self.client, part)
        body = int(pb.createMultiBody(0, col, vis, basePosition=part.center,
                                      physicsClientId=self.client))
        self._body_instance[body] = instance
        if obstacle:
            self._obstacles.add(body)

    def _build(self) -> None:
        h = self.house
        for k, r in enumerate(h.rooms):
            x0, y0, x1, y1 = r.rect
            self.instances[FLOOR_ID_BASE + k] = Instance(FLOOR_ID_BASE + k, "floor", r.name, r.type)
            self.instances[WALL_ID_BASE + k] = Instance(WALL_ID_BASE + k, "wall", r.name, r.type)
            floor = Part(((x0 + x1) / 2, (y0 + y1) / 2, -0.01), ((x1 - x0) / 2, (y1 - y0) / 2,
                                                                  0.01), r.floor_rgb)
            self._add(floor, FLOOR_ID_BASE + k, obstacle=False)
            ceiling = Part((*floor.center[:2], WALL_HEIGHT_M + 0.01), floor.half,
                           (0.93, 0.93, 0.92))
            self._add(ceiling, WALL_ID_BASE + k, obstacle=False)  # counts as the room's walls
        index = {r.name: k for k, r in enumerate(h.rooms)}
        for wb in h.walls:
            room = h.room(wb.room)
            self._add(Part(wb.center, wb.half, room.wall_rgb), WALL_ID_BASE + index[wb.room],
                      obstacle=True)
        for o in h.objects:
            room = h.room(o.room)
            self.instances[o.id] = Instance(o.id, o.category, o.room, room.type)
            for part in o.parts:
                self._add(part, o.id, obstacle=o.blocks)

    def _make_lut(self) -> npt.NDArray[np.int32]:
        """Body id → instance id (0 for none), for the segmentation mask."""
        lut = np.zeros(max(self._body_instance, default=0) + 2, np.int32)
        for body, inst in self._body_instance.items():
            lut[body] = inst
        return lut

    def default_start(self) -> tuple[float, float, float]:
        """A navigable pose nearest the centre of the first living room, facing +x."""
        room = next((r for r in self.house.rooms if r.type == "living room"), self.house.rooms[0])
        x0, y0, x1, y1 = room.rect
        ii, jj = np.nonzero(self.nav.navigable)
        xs, ys = self.nav.to_world(ii, jj)
        k = int(np.argmin(np.hypot(xs - (x0 + x1) / 2, ys - (y0 + y1) / 2)))
        return float(xs[k]), float(ys[k]), 0.0

    # -- setup -----------------------------------------------------------------------------
    def _choose_renderer(self, wanted: str) -> str:
        """Load the EGL plugin before any body exists (it must), or use TinyRenderer.

        ``auto`` takes EGL above 320x240 pixels and TinyRenderer at or below, the faster of
        the two at each size on this project's CPU-only machines (``esc bench render``); a
        fixed rule, so one configuration renders the same images everywhere.
        """
        small = self.config.image_width * self.config.image_height <= 320 * 240
        if wanted == "auto" and small:
            log.info("renderer: TinyRenderer (auto: %dx%d is at most 320x240)",
                     self.config.image_width, self.config.image_height)
            return "tiny"
        if wanted in ("auto", "egl"):
            loader = pkgutil.get_loader("eglRenderer")
            plugin = -1
            if loader is not None:
                plugin = pb.loadPlugin(loader.get_filename(), "_eglRendererPlugin",  # type: ignore[attr-defined]
                                       physicsClientId=self.client)
            if plugin >= 0:
                log.info("renderer: EGL plugin")
                return "egl"
            if wanted == "egl":
                raise RuntimeError("renderer 'egl' requested but the EGL plugin did not load")
            log.info("renderer: TinyRenderer (EGL plugin did not load)")
        return "tiny"

    def _make_robot(self) -> int:
        """The robot's collision cylinder (z 0.05 .. 1.05 m when placed).

        It is parked far below the house between collision checks: PyBullet draws the
        collision shape of a body that has no visual shape, and the camera must not see it.
        """
        r = self.config.robot_radius_m
        col = pb.createCollisionShape(pb.GEOM_CYLINDER, radius=r, height=1.0,
                                      physicsClientId=self.client)
        return int(pb.createMultiBody(0, col, -1, basePosition=PARKED,
                                      physicsClientId=self.client))

    # -- motion ----------------------------------------------------------------------------
    def collides(self, x: float, y: float) -> bool:
        """Whether the robot cylinder at ``(x, y)`` touches a wall or blocking furniture."""
        r = self.config.robot_radius_m
        near = pb.getOverlappingObjects((x - r - 0.05, y - r - 0.05, 0.05),
                                        (x + r + 0.05, y + r + 0.05, 1.05),
                                        physicsClientId=self.client) or []
        bodies = {b for b, _ in near if b in self._obstacles}
        if not bodies:
            return False
        pb.resetBasePositionAndOrientation(self._robot, (x, y, 0.55), (0, 0, 0, 1),
                                           physicsClientId=self.client)
        try:
            return any(pb.getClosestPoints(self._robot, b, 0.0, physicsClientId=self.client)
                       for b in bodies)
        finally:
            pb.resetBasePositionAndOrientation(self._robot, PARKED, (0, 0, 0, 1),
                                               physicsClientId=self.client)

    def step(self, forward_m: float, turn_rad: float) -> float:
        """A continuous control step: turn, then move forward in sub-steps, stopping before a
        collision (no sliding).

        Inputs are clipped to the per-step limits (0.25 m, 30 deg by default).

        :param forward_m: wanted translation along the robot's heading, metres (may be < 0).
        :param turn_rad: wanted rotation, radians, counter-clockwise.
        :return: the distance actually moved, metres.
        :raises ValueError: for non-finite inputs (the robot does not move).
        """
        if not (math.isfinite(forward_m) and math.isfinite(turn_rad)):
            raise ValueError(f"non-finite step ({forward_m}, {turn_rad})")
        c = self.config
        d = float(np.clip(forward_m, -c.max_step_m, c.max_step_m))
        t = float(np.clip(turn_rad, -math.radians(c.max_turn_deg), math.radians(c.max_turn_deg)))
        x, y, yaw = self.pose
        yaw = math.atan2(math.sin(yaw + t), math.cos(yaw + t))
        self.pose = (x, y, yaw)
        return self._translate(d, slide=False)

    def act(self, action: NavAction | int) -> float:
        """One discrete action (Habitat's): MOVE_FORWARD ``max_step_m``, TURN_LEFT/RIGHT
        ``max_turn_deg``, LOOK_UP/DOWN ``look_deg`` within ``±max_tilt_deg``, STOP (nothing
        moves; the referee ends the episode).

        A forward step that meets a wall slides along it when ``allow_sliding`` is on (as
        Habitat-sim's navmesh does by default): each 5 cm sub-step that would collide keeps
        the part of it along the x or the y axis that stays free (the generated houses'
        walls are axis-aligned, so this is the motion along the wall; against round
        furniture it is an approximation).

        :return: the distance actually moved, metres.
        :raises ValueError: for a value that is not an action.
        """
        a = NavAction.parse(int(action))
        c = self.config
        x, y, yaw = self.pose
        if a is NavAction.MOVE_FORWARD:
            return self._translate(c.max_step_m, slide=c.allow_sliding)
        if a in (NavAction.TURN_LEFT, NavAction.TURN_RIGHT):
            t = math.radians(c.max_turn_deg) * (1.0 if a is NavAction.TURN_LEFT else -1.0)
            self.pose = (x, y, math.atan2(math.sin(yaw + t), math.cos(yaw + t)))
        elif a in (NavAction.LOOK_UP, NavAction.LOOK_DOWN):
            d = c.look_deg if a is NavAction.LOOK_DOWN else -c.look_deg
            self.tilt_deg = float(np.clip(self.tilt_deg + d, -c.max_tilt_deg, c.max_tilt_deg))
        return 0.0

    def _translate(self, d: float, slide: bool) -> float:
        """Move ``d`` metres along the heading in 5 cm sub-steps; a sub-step that would
        collide ends the motion, or with ``slide`` keeps its free axis-aligned part.

        :return: the length of the path actually travelled, metres.
        """
        x, y, yaw = self.pose
        moved = 0.0
        n = max(1, math.ceil(abs(d) / 0.05))
        dx, dy = d / n * math.cos(yaw), d / n * math.sin(yaw)
        cut = False
        for _ in range(n):
            if not self.collides(x + dx, y + dy):
                x, y = x + dx, y + dy
                moved += abs(d) / n
                continue
            cut = True
            if not slide:
                break
            # The larger free component first (the one more along the wall).
            options = sorted(((abs(dx), dx, 0.0), (abs(dy), 0.0, dy)), reverse=True)
            for size, sx, sy in options:
                if size > 1e-9 and not self.collides(x + sx, y + sy):
                    x, y = x + sx, y + sy
                    moved += size
                    break
            else:
                break
        if cut:
            self.collisions += 1
        self.pose = (x, y, yaw)
        return moved

    # -- sensing ---------------------------------------------------------------------------
    def _camera(self) -> tuple[object, object, int]:
        """View and projection matrices of the camera at the robot's pose, and the renderer."""
        c, k = self.config, self.intrinsics
        # The optical frame in the world: the robot's planar pose and the camera mount.
        t = self.map_T_optical()
        eye = t[:3, 3]
        forward, down = t[:3, 2], t[:3, 1]  # optical z (viewing direction) and y (down)
        view = pb.computeViewMatrix(eye.tolist(), (eye + forward).tolist(), (-down).tolist(),
                                    physicsClientId=self.client)
        proj = pb.computeProjectionMatrixFOV(k.vfov_deg, k.width / k.height, c.depth_min_m,
                                             c.depth_max_m, physicsClientId=self.client)
        renderer = pb.ER_BULLET_HARDWARE_OPENGL if self.renderer == "egl" else pb.ER_TINY_RENDERER
        return view, proj, int(renderer)

    def _depth(self, zbuf: object) -> npt.NDArray[np.float32]:
        """Metric z-depth (m) from the depth buffer, clipped to the camera's range, computed
        in float64: float32 here moved depths by up to 1e-5 m, enough to change 1 of 40 val
        episode runs (esc 119-0), and the benchmark's sensor stays what it was."""
        c, k = self.config, self.intrinsics
        near, far = c.depth_min_m, c.depth_max_m
        z = np.asarray(zbuf, dtype=np.float64).reshape(k.height, k.width)
        depth = far * near / (far - (far - near) * z)
        out: npt.NDArray[np.float32] = np.clip(depth, near, far).astype(np.float32)
        return out

    @overload
    def render(self) -> tuple[npt.NDArray[np.uint8], npt.NDArray[np.float32],
                              npt.NDArray[np.int32]]: ...

    @overload
    def render(self, segmentation: bool) -> tuple[npt.NDArray[np.uint8],
                                                  npt.NDArray[np.float32],
                                                  npt.NDArray[np.int32] | None]: ...

    def render(self, segmentation: bool = True) -> tuple[
            npt.NDArray[np.uint8], npt.NDArray[np.float32], npt.NDArray[np.int32] | None]:
        """Render the camera view.

        :param segmentation: also render the instance ids (a second pass with EGL); without,
            the third value is None.
        :return: RGB (H, W, 3) uint8; z-depth (H, W) float32 in metres along the optical axis,
            clipped to ``[depth_min_m, depth_max_m]``; instance ids (H, W) int32 (0 for
            nothing; see :attr:`instances`).
        """
        key = (*self.pose, self.tilt_deg, float(segmentation))
        if self.render_cache_frames > 0:
            hit = self._frames.get(key)
            if hit is not None:
                self._frames.move_to_end(key)
                self.render_hits += 1
                rgb_c, depth_c, inst_c = hit
                return rgb_c.copy(), depth_c.copy(), (None if inst_c.size == 0 else
                                                      inst_c.copy())
            self.render_misses += 1
        rgb, depth32, inst = self._render(segmentation)
        if self.render_cache_frames > 0:
            self._frames[key] = (rgb.copy(), depth32.copy(),
                                 np.zeros(0, np.int32) if inst is None else inst.copy())
            while len(self._frames) > self.render_cache_frames:
                self._frames.popitem(last=False)
        return rgb, depth32, inst

    def _render(self, segmentation: bool) -> tuple[
            npt.NDArray[np.uint8], npt.NDArray[np.float32], npt.NDArray[np.int32] | None]:
        k = self.intrinsics
        view, proj, renderer = self._camera()
        # PyBullet's default flags, not 0: with EGL, flags=0 shades the colour image
        # differently (seen in 16% of the pixels) from the default, which renders the same
        # colour image as ER_NO_SEGMENTATION_MASK does.
        extra = {} if segmentation else {"flags": pb.ER_NO_SEGMENTATION_MASK}
        _, _, rgba, zbuf, seg = pb.getCameraImage(
            k.width, k.height, view, proj, renderer=renderer, physicsClientId=self.client,
            **extra)
        rgb: npt.NDArray[np.uint8] = np.asarray(cv2.cvtColor(
            np.asarray(rgba, dtype=np.uint8).reshape(k.height, k.width, 4), cv2.COLOR_RGBA2RGB),
            np.uint8)
        depth32 = self._depth(zbuf)
        if not segmentation:
            return rgb, depth32, None
        # Body id in the low 24 bits (-1, nothing, becomes 0xFFFFFF); the LUT's last entry is
        # 0, and "clip" sends every id beyond it there.
        body = np.asarray(seg, dtype=np.int32).reshape(k.height, k.width) & 0xFFFFFF
        inst: npt.NDArray[np.int32] = np.take(self._lut, body, mode="clip")
        return rgb, depth32, inst

    def render_reference(
        self,
    ) -> tuple[npt.NDArray[np.uint8], npt.NDArray[np.float32], npt.NDArray[np.int32]]:
        """:meth:`render` as first written (int64 ids, slicing for RGB): the reference of
        ``esc bench render`` and of the tests."""
        k = self.intrinsics
        view, proj, renderer = self._camera()
        _, _, rgba, zbuf, seg = pb.getCameraImage(
            k.width, k.height, view, proj, renderer=renderer,
            physicsClientId=self.client)
        rgb = np.asarray(rgba, dtype=np.uint8).reshape(k.height, k.width, 4)[:, :, :3].copy()
        depth32 = self._depth(zbuf)
        seg_ids = np.asarray(seg, dtype=np.int64).reshape(k.height, k.width)
        body = np.where(seg_ids < 0, -1, seg_ids & 0xFFFFFF)
        ok = (body >= 0) & (body < self._lut.size)
        inst = np.where(ok, self._lut[np.clip(body, 0, self._lut.size - 1)], 0).astype(np.int32)
        return rgb, depth32, inst

    def close(self) -> None:
        """Disconnect from PyBullet."""
        if self.client >= 0:
            pb.disconnect(physicsClientId=self.client)
            self.client = -1
