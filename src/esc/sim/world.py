"""A PyBullet world with a kinematic cylinder robot and an RGB-D camera on it.

Frames: the world frame is ``odom`` (= ``map`` in simulation), z up, metres; the robot pose is
``(x, y, yaw)`` of ``base_link`` in it, yaw counter-clockwise from +x in radians.

The scene builder here is a small fixed room (``demo_room``); the procedural houses of the
benchmark plug in through :class:`Scene` the same way.
"""

from __future__ import annotations

import logging
import math
import pkgutil
from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np
import numpy.typing as npt
import pybullet as pb

from esc.sim.config import SimConfig

log = logging.getLogger(__name__)

WALL_HEIGHT_M = 2.5


@dataclass
class Body:
    """One static body of the scene with its semantics.

    :param body_id: PyBullet body id.
    :param category: object category (``wall``, ``floor``, ``chair``, ...).
    :param room: name of the room it stands in, empty when none.
    """

    body_id: int
    category: str
    room: str = ""


@dataclass
class Scene:
    """What a scene builder returns: its bodies and a free start pose."""

    bodies: list[Body] = field(default_factory=list)
    start: tuple[float, float, float] = (0.0, 0.0, 0.0)


def _box(client: int, center: tuple[float, float, float], half: tuple[float, float, float],
         rgba: tuple[float, float, float, float]) -> int:
    col = pb.createCollisionShape(pb.GEOM_BOX, halfExtents=half, physicsClientId=client)
    vis = pb.createVisualShape(pb.GEOM_BOX, halfExtents=half, rgbaColor=rgba,
                               physicsClientId=client)
    return int(pb.createMultiBody(0, col, vis, basePosition=center, physicsClientId=client))


def demo_room(client: int, seed: int) -> Scene:
    """A 6 m x 4 m room with a few furniture-sized boxes; ``seed`` shifts their colours.

    Room spans x in [-3, 3], y in [-2, 2]; walls 0.1 m thick, 2.5 m high.
    """
    rng = np.random.default_rng(seed)
    s = Scene(start=(-1.5, 0.0, 0.0))
    s.bodies.append(Body(_box(client, (0, 0, -0.05), (3.2, 2.2, 0.05), (0.75, 0.7, 0.6, 1)),
                         "floor", "living room"))
    h = WALL_HEIGHT_M / 2
    wall = (0.9, 0.9, 0.85, 1.0)
    for center, half in (
        ((0.0, 2.05, h), (3.1, 0.05, h)),
        ((0.0, -2.05, h), (3.1, 0.05, h)),
        ((3.05, 0.0, h), (0.05, 2.1, h)),
        ((-3.05, 0.0, h), (0.05, 2.1, h)),
    ):
        s.bodies.append(Body(_box(client, center, half, wall), "wall", "living room"))
    furniture = (
        ("sofa", (1.8, 1.5, 0.4), (0.9, 0.4, 0.4)),
        ("table", (1.0, -0.6, 0.375), (0.6, 0.4, 0.375)),
        ("cabinet", (2.7, -1.6, 0.5), (0.25, 0.35, 0.5)),
    )
    for category, center, half in furniture:
        rgba = (*rng.uniform(0.2, 0.9, 3).tolist(), 1.0)
        s.bodies.append(Body(_box(client, center, half, tuple(rgba)), category, "living room"))
    return s


SceneBuilder = Callable[[int, int], Scene]


class World:
    """The simulated robot in a static scene.

    :param config: robot, camera and stepping configuration.
    :param scene: builds the scene in a PyBullet client from the house seed.
    """

    def __init__(self, config: SimConfig, scene: SceneBuilder = demo_room) -> None:
        self.config = config
        self.intrinsics = config.intrinsics()
        self.client = pb.connect(pb.DIRECT)
        self.renderer = self._choose_renderer(config.renderer)
        self.scene = scene(self.client, config.house_seed)
        self._robot = self._make_robot()
        self.pose = self.scene.start
        self._place_robot()

    # -- setup -----------------------------------------------------------------------------
    def _choose_renderer(self, wanted: str) -> str:
        """Load the EGL plugin before any body exists (it must), else use TinyRenderer."""
        if wanted in ("auto", "egl"):
            loader = pkgutil.get_loader("eglRenderer")
            plugin = -1
            if loader is not None:
                plugin = pb.loadPlugin(loader.get_filename(), "_eglRendererPlugin",  # type: ignore[attr-defined]
                                       physicsClientId=self.client)
            if plugin >= 0:
                log.info("renderer: EGL plugin (hardware OpenGL path, software Mesa here)")
                return "egl"
            if wanted == "egl":
                raise RuntimeError("renderer 'egl' requested but the EGL plugin did not load")
            log.info("renderer: TinyRenderer (EGL plugin did not load)")
        return "tiny"

    def _make_robot(self) -> int:
        r = self.config.robot_radius_m
        col = pb.createCollisionShape(pb.GEOM_CYLINDER, radius=r, height=1.0,
                                      physicsClientId=self.client)
        # Invisible to the camera: the camera sits inside the robot.
        return int(pb.createMultiBody(0, col, -1, basePosition=(0, 0, 0.55),
                                      physicsClientId=self.client))

    def _place_robot(self) -> None:
        x, y, yaw = self.pose
        pb.resetBasePositionAndOrientation(
            self._robot, (x, y, 0.55), pb.getQuaternionFromEuler((0, 0, yaw)),
            physicsClientId=self.client)

    # -- motion ----------------------------------------------------------------------------
    def collides(self, x: float, y: float) -> bool:
        """Whether the robot cylinder at ``(x, y)`` touches any body other than the floor."""
        pb.resetBasePositionAndOrientation(self._robot, (x, y, 0.55), (0, 0, 0, 1),
                                           physicsClientId=self.client)
        try:
            for b in self.scene.bodies:
                if b.category == "floor":
                    continue
                if pb.getClosestPoints(self._robot, b.body_id, 0.0, physicsClientId=self.client):
                    return True
            return False
        finally:
            self._place_robot()

    def step(self, forward_m: float, turn_rad: float) -> float:
        """Turn, then move forward in sub-steps, stopping before a collision.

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
        moved = 0.0
        n = max(1, math.ceil(abs(d) / 0.05))
        for _ in range(n):
            nx, ny = x + d / n * math.cos(yaw), y + d / n * math.sin(yaw)
            if self.collides(nx, ny):
                break
            x, y = nx, ny
            moved += abs(d) / n
        self.pose = (x, y, yaw)
        self._place_robot()
        return moved

    # -- sensing ---------------------------------------------------------------------------
    def render(
        self,
    ) -> tuple[npt.NDArray[np.uint8], npt.NDArray[np.float32], npt.NDArray[np.int32]]:
        """Render the camera view.

        :return: RGB (H, W, 3) uint8; z-depth (H, W) float32 in metres along the optical axis,
            clipped to ``[depth_min_m, depth_max_m]``; segmentation (H, W) int32 of PyBullet
            body ids (-1 for background).
        """
        c, k = self.config, self.intrinsics
        x, y, yaw = self.pose
        eye = (x, y, c.camera_height_m)
        target = (x + math.cos(yaw), y + math.sin(yaw), c.camera_height_m)
        view = pb.computeViewMatrix(eye, target, (0, 0, 1), physicsClientId=self.client)
        near, far = c.depth_min_m, c.depth_max_m
        proj = pb.computeProjectionMatrixFOV(k.vfov_deg, k.width / k.height, near, far,
                                             physicsClientId=self.client)
        renderer = pb.ER_BULLET_HARDWARE_OPENGL if self.renderer == "egl" else pb.ER_TINY_RENDERER
        _, _, rgba, zbuf, seg = pb.getCameraImage(
            k.width, k.height, view, proj, renderer=renderer,
            physicsClientId=self.client)
        rgb = np.asarray(rgba, dtype=np.uint8).reshape(k.height, k.width, 4)[:, :, :3].copy()
        z = np.asarray(zbuf, dtype=np.float64).reshape(k.height, k.width)
        depth = far * near / (far - (far - near) * z)
        depth32: npt.NDArray[np.float32] = np.clip(depth, near, far).astype(np.float32)
        seg_ids = np.asarray(seg, dtype=np.int64).reshape(k.height, k.width)
        body = np.where(seg_ids < 0, -1, seg_ids & 0xFFFFFF).astype(np.int32)
        return rgb, depth32, body

    def close(self) -> None:
        """Disconnect from PyBullet."""
        if self.client >= 0:
            pb.disconnect(physicsClientId=self.client)
            self.client = -1
