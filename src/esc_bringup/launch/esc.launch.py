"""The esc-ros graph for ``ros2 launch esc_bringup esc.launch.py``.

The same graph as ``esc launch``, from the same place: the node list is ``esc.launch.GRAPH``
and the per-node parameters on top of the parameter file come from
``esc.launch.graph_overrides``. Arguments (``ros2 launch esc_bringup esc.launch.py
--show-args`` lists them):

* ``goal``: object to find: the planner's ``goal`` parameter, which it latches on ``/esc/goal``
  for the other nodes (so with ``nodes`` leaving out the planner, publish a goal yourself);
* ``episode``: a benchmark episode ``SPLIT/ID`` (its house, start and goal);
* ``seed``: house seed of the simulator; ``lockstep``: the reproducible benchmark mode;
* ``params_file``: a ROS 2 parameter file (default: this package's ``params/esc.yaml``);
* ``use_sim_time``: the clock of every node but the simulator;
* ``nodes``: comma-separated node names to start, ``all`` or ``robot`` (every node but the
  simulator, for a real robot);
* ``record``: a bag folder to record every graph topic to (``esc bag record``);
* ``autostart``: the managed nodes (perception, mapping, reasoning, planner) start unconfigured
  and esc_bringup's ``lifecycle_manager`` brings them up through their lifecycle transitions
  (configure all, then activate all, as nav2_lifecycle_manager); ``autostart:=false`` leaves
  them unconfigured until ``ros2 service call /lifecycle_manager/startup std_srvs/srv/Trigger``
  (or ``ros2 lifecycle set``).

A bad value is refused with one line before anything starts.
"""

from __future__ import annotations

import math
import sys
import tempfile
from pathlib import Path

from ament_index_python.packages import get_package_share_directory
from launch import LaunchDescription
from launch.actions import DeclareLaunchArgument, ExecuteProcess, OpaqueFunction, Shutdown
from launch.substitutions import LaunchConfiguration
from launch_ros.actions import Node

from esc.launch import (
    GRAPH,
    MANAGED,
    MANAGER,
    NOT_RESPAWNED,
    ROBOT,
    SIM_NODE,
    camera_remaps,
    graph_overrides,
    select_nodes,
    write_overrides,
)

SIM = "sim_bridge_node"

ARGUMENTS = (
    ("goal", "", "Object to find, latched on /esc/goal (empty: none; send one later)."),
    ("episode", "", "Benchmark episode SPLIT/ID to run, e.g. val/1000-0 (its house, start "
     "and goal)."),
    ("seed", "", "House seed of the simulator (an integer >= 0; empty: the parameter "
     "file's)."),
    ("lockstep", "false", "true: the simulator steps once per planner answer (reproducible)."),
    ("params_file", "", "ROS 2 parameter file (empty: esc_bringup's params/esc.yaml)."),
    ("use_sim_time", "", "true or false for every node but the simulator (empty: the "
     "parameter file's, true)."),
    ("nodes", "all", f"Nodes to start: all, robot ({', '.join(ROBOT)}), or a comma-separated "
     "list."),
    ("record", "", "Record every graph topic to this new bag folder (empty: no recording)."),
    ("autostart", "true", "true: the lifecycle manager configures and activates the managed "
     "nodes at once; false: they wait unconfigured for /lifecycle_manager/startup or "
     "`ros2 lifecycle set`."),
    ("camera", "sim", "Camera topics: sim (the graph's names) or realsense "
     "(realsense2_camera's /camera/camera/..., depth aligned to colour), remapped for every "
     "node but the simulator."),
    ("one_process", "false", "true: the robot's nodes in one process (esc_bringup graph_node, "
     "a multi-threaded executor) instead of one each; the simulator keeps its own."),
    ("respawn", "false", "true: restart a node that dies (launch_ros respawn)."),
    ("respawn_delay", "1.0", "Seconds before a dead node restarts (0 to 60)."),
)


class LaunchArgumentError(ValueError):
    """A launch argument out of range; the message names it."""


def _bool(name: str, text: str) -> bool:
    if text.lower() in ("true", "1", "yes"):
        return True
    if text.lower() in ("false", "0", "no"):
        return False
    raise LaunchArgumentError(f"{name}:={text!r}: expected true or false")


def _nodes(text: str) -> list[str]:
    try:
        return select_nodes(text)
    except ValueError as exc:
        raise LaunchArgumentError(f"nodes:={text!r}: {exc}") from None


def _episode(text: str) -> tuple[tuple[str, str, int] | None, str]:
    """``(split, id, house seed)`` and the goal of ``SPLIT/ID``, or (None, "")."""
    if not text:
        return None, ""
    from esc.sim.episodes import EpisodeError, find_episode

    try:
        split, ep = find_episode(text)
    except EpisodeError as exc:
        raise LaunchArgumentError(f"episode:={text!r}: {exc}") from None
    return (split, ep.episode_id, ep.house_seed), ep.goal


def _setup(context: object) -> list[object]:
    def arg(name: str) -> str:
        return str(LaunchConfiguration(name).perform(context)).strip()  # type: ignore[arg-type]

    try:
        episode, episode_goal = _episode(arg("episode"))
        goal = arg("goal") or episode_goal
        seed_text = arg("seed")
        if seed_text and (not seed_text.isdigit() or int(seed_text) > 2**31 - 1):
            raise LaunchArgumentError(f"seed:={seed_text!r}: expected an integer in "
                                      f"[0, {2**31 - 1}]")
        seed = int(seed_text) if seed_text else None
        lockstep = _bool("lockstep", arg("lockstep"))
        sim_time = _bool("use_sim_time", arg("use_sim_time")) if arg("use_sim_time") else None
        nodes = _nodes(arg("nodes"))
        try:
            remaps = camera_remaps(arg("camera"))
        except ValueError as exc:
            raise LaunchArgumentError(f"camera:={arg('camera')!r}: {exc}") from None
        params = Path(arg("params_file") or Path(get_package_share_directory("esc_bringup"))
                      / "params" / "esc.yaml")
        if not params.is_file():
            raise LaunchArgumentError(f"params_file:={str(params)!r}: no such file")
    except LaunchArgumentError as exc:
        print(f"[esc.launch.py] error: {exc}", file=sys.stderr)
        return [Shutdown(reason=str(exc))]
    scratch = Path(tempfile.mkdtemp(prefix="esc-ros2-launch-"))
    actions: list[object] = []
    record = arg("record")
    try:
        respawn = _bool("respawn", arg("respawn"))
        autostart = _bool("autostart", arg("autostart"))
        one_process = _bool("one_process", arg("one_process"))
        delay_text = arg("respawn_delay")
        try:
            delay = float(delay_text)
        except ValueError:
            delay = math.nan
        if not 0.0 <= delay <= 60.0:
            raise LaunchArgumentError(f"respawn_delay:={delay_text!r}: expected seconds in "
                                      "[0, 60]")
    except LaunchArgumentError as exc:
        print(f"[esc.launch.py] error: {exc}", file=sys.stderr)
        return [Shutdown(reason=str(exc))]
    if record:
        actions.append(ExecuteProcess(
            cmd=[sys.executable, "-m", "esc.cli", "bag", "record", record], output="screen",
            name="recorder", sigterm_timeout="10"))
    shared_files: list[str] = [str(params)]
    for spec in GRAPH:
        if spec.name not in nodes:
            continue
        overrides = graph_overrides(spec, seed=seed, lockstep=lockstep, episode=episode,
                                    use_sim_time=sim_time, goal=goal, managed=True)
        files = [str(params)]
        if overrides:
            files.append(str(write_overrides(spec, overrides, scratch)))
        if one_process and spec.name != SIM_NODE:  # the simulator keeps its own process
            shared_files += files[1:]  # each file's sections are keyed by node name
            continue
        actions.append(Node(package=spec.package, executable=spec.executable, name=spec.name,
                            parameters=files, output="screen",
                            remappings=remaps if spec.name != SIM_NODE else [],
                            respawn=respawn and spec.name not in NOT_RESPAWNED,
                            respawn_delay=delay))
    robot = [s.name for s in GRAPH if s.name in nodes and s.name != SIM_NODE]
    if one_process and robot:
        actions.append(Node(package="esc_bringup", executable="graph_node", arguments=robot,
                            parameters=shared_files, output="screen", remappings=remaps))
    managed = [name for name in MANAGED if name in nodes]
    if managed:  # as nav2_lifecycle_manager: configure all, then activate all
        actions.append(Node(package=MANAGER.package, executable=MANAGER.executable,
                            name=MANAGER.name, output="screen",
                            parameters=[{"node_names": managed, "autostart": autostart}]))
    return actions


def generate_launch_description() -> LaunchDescription:
    """The graph: every argument declared with its default and description."""
    declared = [DeclareLaunchArgument(name, default_value=default, description=text)
                for name, default, text in ARGUMENTS]
    return LaunchDescription([*declared, OpaqueFunction(function=_setup)])
