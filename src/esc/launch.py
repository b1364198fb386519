"""Start the node graph as separate processes and stop it cleanly (``esc launch``).

Each node runs as ``<prefix>/lib/<pkg>/<exe> --ros-args --params-file FILE ...``, resolved
through the ament index exactly as ``ros2 run`` would. On SIGINT/SIGTERM every child gets
SIGINT (the Jazzy shutdown path), then SIGTERM, then SIGKILL, each after a grace period; every
child also gets SIGTERM from the kernel if the launcher dies (``PR_SET_PDEATHSIG``), so no
process outlives it.
"""

from __future__ import annotations

import contextlib
import ctypes
import os
import signal
import subprocess
import sys
import threading
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import IO

import yaml

from esc import ament
from esc.lifecycle_plan import GRAPH_NODES


@dataclass(frozen=True)
class NodeSpec:
    """One node of the graph: ``ros2 run <package> <executable>``."""

    package: str
    executable: str

    @property
    def name(self) -> str:
        """Node name (the executable's name, as each node names itself)."""
        return self.executable


GRAPH: tuple[NodeSpec, ...] = (
    NodeSpec("esc_sim_bridge", "sim_bridge_node"),
    NodeSpec("esc_perception", "perception_node"),
    NodeSpec("esc_mapping", "mapping_node"),
    NodeSpec("esc_reasoning", "reasoning_node"),
    NodeSpec("esc_planner", "planner_node"),
)

# Nodes with a lockstep parameter of their own (perception needs none: it grounds each frame
# once either way).
LOCKSTEP_NODES = ("mapping_node", "planner_node")
SIM_NODE = "sim_bridge_node"
ROBOT = tuple(spec.name for spec in GRAPH if spec.name != SIM_NODE)  # a robot: no simulator
# The lifecycle nodes, in bring-up order (esc.lifecycle_plan.GRAPH_NODES): the planner last.
MANAGED = GRAPH_NODES
MANAGER = NodeSpec("esc_bringup", "lifecycle_manager")


# The camera topics of a driver, as the graph's names remapped to the driver's (``esc launch
# --camera NAME``, ``camera:=NAME``): applied to every node but the simulator.
CAMERAS: dict[str, dict[str, str]] = {
    "sim": {},
    # realsense2_camera (ROS 2 wrapper 4.x, `align_depth.enable: true`): namespace and node
    # both "camera"; depth aligned to colour, 16UC1 millimetres, with the colour intrinsics.
    "realsense": {
        "/camera/color/image_raw": "/camera/camera/color/image_raw",
        "/camera/depth/image_raw": "/camera/camera/aligned_depth_to_color/image_raw",
        "/camera/camera_info": "/camera/camera/aligned_depth_to_color/camera_info",
    },
}


def camera_remaps(camera: str) -> list[tuple[str, str]]:
    """The ``(graph topic, driver topic)`` remaps of a camera driver.

    :raises ValueError: an unknown camera (the message lists the known ones).
    """
    if camera not in CAMERAS:
        raise ValueError(f"camera {camera!r}: expected one of {', '.join(CAMERAS)}")
    return sorted(CAMERAS[camera].items())


def select_nodes(text: str) -> list[str]:
    """The node names of ``all``, ``robot`` (every node but the simulator) or a
    comma-separated list, in graph order.

    :raises ValueError: for an unknown name or an empty list, naming the known ones.
    """
    names = [n.strip() for n in text.split(",") if n.strip()]
    if names == ["all"]:
        return [spec.name for spec in GRAPH]
    if names == ["robot"]:
        return list(ROBOT)
    unknown = [n for n in names if n not in {spec.name for spec in GRAPH}]
    if unknown or not names:
        raise ValueError(f"unknown {', '.join(unknown) or '(none)'}; expected all, robot or "
                         f"some of {', '.join(spec.name for spec in GRAPH)}")
    return [spec.name for spec in GRAPH if spec.name in names]


def graph_overrides(spec: NodeSpec, *, seed: int | None = None, lockstep: bool = False,
                    episode: tuple[str, str, int] | None = None,
                    use_sim_time: bool | None = None, goal: str = "",
                    managed: bool = False, episode_goal: str = "") -> dict[str, object]:
    """The parameters ``esc launch`` and ``ros2 launch esc_bringup esc.launch.py`` give one
    node on top of the parameter file (the one place both take them from).

    :param seed: house seed of the simulator.
    :param lockstep: the simulator steps once per planner answer; mapping and the planner
        answer every observation once.
    :param episode: ``(split, episode id, house seed)`` of a benchmark episode to run; the
        planner then acts in the benchmark's discrete action space (``action_space``).
    :param use_sim_time: override of the graph's clock for every node but the simulator
        (which is the clock); None keeps the parameter file's.
    :param goal: the planner's start goal, which it latches on ``/esc/goal`` (``ros2
        launch``; ``esc launch`` latches the goal itself).
    :param managed: a lifecycle manager brings the managed nodes up: they start with
        ``autostart`` false and wait unconfigured.
    :param episode_goal: with ``episode``: its goal replaced by this one (same house and
        start; the simulator's ``episode_goal``).
    """
    out: dict[str, object] = {}
    if managed and spec.name in MANAGED:
        out["autostart"] = False
    if spec.executable == "sim_bridge_node":
        if seed is not None:
            out["house_seed"] = int(seed)
        if lockstep:
            out["mode"] = "lockstep"
        if episode is not None:
            out.update(episode_split=episode[0], episode_id=episode[1], house_seed=episode[2])
            if episode_goal:
                out["episode_goal"] = episode_goal
    elif use_sim_time is not None:
        out["use_sim_time"] = bool(use_sim_time)
    if lockstep and spec.executable in LOCKSTEP_NODES:
        out["lockstep"] = True
    if goal and spec.executable == "planner_node":
        out["goal"] = goal
    if episode is not None and spec.executable == "mapping_node":
        from esc.sim.episodes import SPLITS
        from esc.sim.house import MAP_ORIGIN_M
        profile = SPLITS[episode[0]].profile if episode[0] in SPLITS else "small"
        if profile != "small":  # the profile's map window (esc.sim.house.MAP_ORIGIN_M)
            out["origin_x_m"], out["origin_y_m"] = MAP_ORIGIN_M[profile]
    if episode is not None and spec.executable == "planner_node":
        out["action_space"] = "discrete"
    return out


_PR_SET_PDEATHSIG = 1


def child_preexec() -> None:
    """Run in every child of the launcher between fork and exec (public for tests and tools
    that start a node the way the launcher does)."""
    try:
        libc = ctypes.CDLL("libc.so.6", use_errno=True)
        libc.prctl(_PR_SET_PDEATHSIG, signal.SIGTERM)
        # A launcher started in the background by a non-interactive shell (`make demo &`,
        # nohup, some CI runners) inherits SIGINT ignored, and exec keeps it ignored: the
        # nodes would then not stop on the SIGINT the launcher sends them. SIG_DFL (0) lets
        # Python install its KeyboardInterrupt handler again. libc, not signal.signal: this
        # may run in a thread other than the main one.
        libc.signal(signal.SIGINT, 0)
    except OSError:
        pass
    os.setpgrp()  # own process group: the terminal's Ctrl-C reaches the launcher only


NOT_RESPAWNED = ("sim_bridge_node",)  # the world of an episode: its death ends the episode
RESPAWN_FIRST_S = 1.0  # s: delay before the first restart of a dead child
RESPAWN_MAX_S = 30.0  # s: the back-off doubles up to this
RESPAWN_STABLE_S = 60.0  # s: a child that lived this long restarts again after the first delay


def respawn_delay(restarts: int, lived_s: float) -> float:
    """Seconds to wait before restarting a child that has been restarted ``restarts`` times
    and lived ``lived_s`` this time: 1, 2, 4, … 30 s, back to 1 s after a stable run (as
    launch_ros's ``respawn`` with a back-off instead of its fixed ``respawn_delay``).

    >>> [respawn_delay(n, 5.0) for n in range(7)]
    [1.0, 2.0, 4.0, 8.0, 16.0, 30.0, 30.0]
    >>> respawn_delay(6, 120.0)
    1.0
    """
    if lived_s >= RESPAWN_STABLE_S:
        return RESPAWN_FIRST_S
    return min(RESPAWN_MAX_S, RESPAWN_FIRST_S * 2.0 ** restarts)


@dataclass
class Child:
    """A started process (the current one of its name, when it is respawned)."""

    name: str
    proc: subprocess.Popen[bytes]
    pump: threading.Thread | None = None
    ready_marker: str | None = None
    ready: threading.Event = field(default_factory=threading.Event)
    argv: list[str] = field(default_factory=list)
    env: dict[str, str] | None = None
    respawn: bool = False
    restarts: int = 0
    started_at: float = field(default_factory=time.monotonic)
    restart_at: float | None = None  # when a dead, respawning child starts again
    exits: list[int] = field(default_factory=list)  # exit statuses of its earlier processes


class Supervisor:
    """Starts processes, prefixes their output with their name, and stops them all.

    :param out: where children's output goes, line by line, as ``[name] line``.
    """

    def __init__(self, out: IO[str] | None = None) -> None:
        self.out = out or sys.stdout
        self.children: list[Child] = []
        self._lock = threading.Lock()

    def start(self, name: str, argv: Sequence[str], env: dict[str, str] | None = None,
              ready_marker: str | None = None, respawn: bool = False) -> Child:
        """Start ``argv`` as a child named ``name``.

        :param ready_marker: text of the output line that says the child is ready; its
            ``ready`` event is set when the line appears (at once when None).
        :param respawn: restart it when it dies (:meth:`respawn_dead`, with a back-off).
        """
        child = Child(name, self._popen(argv, env), ready_marker=ready_marker,
                      argv=list(argv), env=env, respawn=respawn)
        if ready_marker is None:
            child.ready.set()
        self._start_pump(child)
        self.children.append(child)
        return child

    @staticmethod
    def _popen(argv: Sequence[str], env: dict[str, str] | None) -> subprocess.Popen[bytes]:
        return subprocess.Popen(
            list(argv), env=env, stdin=subprocess.DEVNULL, stdout=subprocess.PIPE,
            stderr=subprocess.STDOUT, preexec_fn=child_preexec)

    def _start_pump(self, child: Child) -> None:
        child.pump = threading.Thread(target=self._pump, args=(child, child.proc), daemon=True)
        child.pump.start()

    def _say(self, line: str) -> None:
        with self._lock:
            print(f"[launch] {line}", file=self.out, flush=True)

    def respawn_dead(self, now: float | None = None) -> list[str]:
        """Restart respawning children that died, each after its back-off.

        :return: names of the children restarted now.
        """
        now = time.monotonic() if now is None else now
        started = []
        for c in self.children:
            if not c.respawn or c.proc.poll() is None:
                continue
            if c.restart_at is None:
                delay = respawn_delay(c.restarts, now - c.started_at)
                if delay == RESPAWN_FIRST_S:
                    c.restarts = 0  # it had run stably: the back-off starts over
                c.restart_at = now + delay
                self._say(f"{c.name} exited with status {c.proc.returncode}; restarting it "
                          f"in {delay:g} s (restart {c.restarts + 1})")
            if now >= c.restart_at:
                c.exits.append(int(c.proc.returncode))
                c.proc = self._popen(c.argv, c.env)
                c.restarts += 1
                c.started_at, c.restart_at = now, None
                self._start_pump(c)
                started.append(c.name)
        return started

    def _pump(self, child: Child, proc: subprocess.Popen[bytes]) -> None:
        assert proc.stdout is not None
        for raw in iter(proc.stdout.readline, b""):
            line = raw.decode(errors="replace").rstrip()
            if child.ready_marker is not None and child.ready_marker in line:
                child.ready.set()
            if line:
                with self._lock:
                    print(f"[{child.name}] {line}", file=self.out, flush=True)

    def first_exited(self) -> Child | None:
        """A child that has exited and is not respawned, if any."""
        return next((c for c in self.children
                     if not c.respawn and c.proc.poll() is not None), None)

    def stop(self, grace_s: float = 5.0, last: Sequence[str] = ()) -> dict[str, int]:
        """SIGINT every child, then SIGTERM, then SIGKILL its process group.

        :param last: children stopped only once the others have (a recorder: it takes what
            the nodes publish while they stop).
        :return: exit status per child name (negative: killed by that signal).
        """
        for group in ([c for c in self.children if c.name not in last],
                      [c for c in self.children if c.name in last]):
            for sig in (signal.SIGINT, signal.SIGTERM, signal.SIGKILL):
                alive = [c for c in group if c.proc.poll() is None]
                if not alive:
                    break
                for c in alive:
                    with contextlib.suppress(ProcessLookupError):
                        os.killpg(c.proc.pid, sig)
                deadline = time.monotonic() + grace_s
                while time.monotonic() < deadline and any(c.proc.poll() is None
                                                          for c in alive):
                    time.sleep(0.05)
        for c in self.children:
            c.proc.wait()
            # Anything the child left in its group goes too.
            with contextlib.suppress(ProcessLookupError, PermissionError):
                os.killpg(c.proc.pid, signal.SIGKILL)
            if c.pump is not None:
                c.pump.join(timeout=1.0)
        return {c.name: int(c.proc.returncode) for c in self.children}


def write_overrides(spec: NodeSpec, overrides: dict[str, object], folder: Path) -> Path:
    """A parameter file with ``overrides`` for one node.

    Given after the main file, its node section wins. (A plain ``-p name:=value`` lands in
    the ``/**`` section, which a node's own section in the main file overrides in rclpy.)
    """
    path = folder / f"{spec.name}_overrides.yaml"
    path.write_text(yaml.safe_dump({spec.name: {"ros__parameters": dict(overrides)}}))
    return path


def node_argv(spec: NodeSpec, params_files: Sequence[Path],
              env: dict[str, str] | None = None,
              remaps: Sequence[tuple[str, str]] = ()) -> list[str]:
    """The command line that starts one node, as ``ros2 run`` would; later files win.

    :param remaps: ``(from, to)`` topic remaps (``-r from:=to``).
    :raises ament.NotInstalledError: when the executable is not installed.
    """
    argv = [str(ament.executable(spec.package, spec.executable, env)), "--ros-args"]
    for f in params_files:
        argv += ["--params-file", str(f)]
    for src, dst in remaps:
        argv += ["-r", f"{src}:={dst}"]
    return argv


ONE_PROCESS = NodeSpec("esc_bringup", "graph_node")


def one_process_argv(argvs: Sequence[tuple[str, Sequence[str]]],
                     env: dict[str, str] | None = None) -> list[str]:
    """One ``graph_node`` command line for the nodes of ``argvs`` (their :func:`node_argv`):
    the node names, then every parameter file and remap once, in order (each file's sections
    are keyed by node name, so one node's overrides never reach another).

    :raises ValueError: two nodes remap one topic differently (one process has one set).
    """
    files: list[str] = []
    remaps: dict[str, str] = {}
    for _name, argv in argvs:
        rest = list(argv[argv.index("--ros-args") + 1:])
        for flag, value in zip(rest[::2], rest[1::2], strict=True):
            if flag == "--params-file" and value not in files:
                files.append(value)
            elif flag == "-r":
                src, _, dst = value.partition(":=")
                if remaps.setdefault(src, dst) != dst:
                    raise ValueError(f"one process cannot remap {src} to both "
                                     f"{remaps[src]} and {dst}")
    out = [str(ament.executable(ONE_PROCESS.package, ONE_PROCESS.executable, env)),
           *(name for name, _ in argvs), "--ros-args"]
    for f in files:
        out += ["--params-file", f]
    for src, dst in remaps.items():
        out += ["-r", f"{src}:={dst}"]
    return out


class StopRequested:
    """Turns SIGINT/SIGTERM into a flag for the supervising loop."""

    def __init__(self) -> None:
        self.signal: int | None = None
        self._old: dict[int, object] = {}

    def __enter__(self) -> StopRequested:
        for sig in (signal.SIGINT, signal.SIGTERM):
            self._old[sig] = signal.signal(sig, self._handle)
        return self

    def _handle(self, signum: int, _frame: object) -> None:
        self.signal = signum

    def __exit__(self, *exc: object) -> None:
        for sig, handler in self._old.items():
            signal.signal(sig, handler)  # type: ignore[arg-type]

    def __bool__(self) -> bool:
        return self.signal is not None


def supervise(sup: Supervisor, stop: StopRequested, duration_s: float | None,
              on_tick: Callable[[], None] | None = None,
              done: Callable[[], bool] | None = None) -> tuple[str, Child | None]:
    """Wait until a stop signal, the duration, a child exiting on its own, or ``done()``.

    :return: ``("signal" | "duration" | "child_exited" | "done", the exited child or None)``.
    """
    start = time.monotonic()
    while True:
        if stop:
            return "signal", None
        if done is not None and done():
            return "done", None
        if duration_s is not None and time.monotonic() - start >= duration_s:
            return "duration", None
        child = sup.first_exited()
        if child is not None:
            return "child_exited", child
        sup.respawn_dead()
        if on_tick is not None:
            on_tick()
        time.sleep(0.1)


def default_params_file() -> Path:
    """The graph's parameter file: the installed ``esc_bringup`` share's ``params/esc.yaml``,
    else the source tree's."""
    from esc import ament

    try:
        return ament.share_dir("esc_bringup") / "params" / "esc.yaml"
    except ament.NotInstalledError:
        return Path(__file__).resolve().parents[1] / "esc_bringup" / "params" / "esc.yaml"


def launch_env(domain_id: int | None = None) -> dict[str, str]:
    """The environment of the graph's processes: this one's, with the ROS domain
    (``domain_id``, else the inherited one), the shared-memory FastDDS profile and
    localhost discovery unless already set, and unbuffered Python output."""
    env = dict(os.environ)
    if domain_id is not None:
        env["ROS_DOMAIN_ID"] = str(domain_id)
    profile = Path(__file__).resolve().parents[1] / "esc_bringup" / "config" / "fastdds_shm.xml"
    try:
        from esc import ament

        profile = ament.share_dir("esc_bringup") / "config" / "fastdds_shm.xml"
    except Exception:
        pass
    env.setdefault("FASTRTPS_DEFAULT_PROFILES_FILE", str(profile))
    env.setdefault("ROS_AUTOMATIC_DISCOVERY_RANGE", "LOCALHOST")
    env["PYTHONUNBUFFERED"] = "1"
    return env
