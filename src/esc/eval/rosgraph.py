"""Episodes through the full ROS graph: the product, as a robot would run it.

One graph of node processes per worker, in a ROS domain of its own, the simulator in
lockstep (the default: reproducible) or in realtime (``realtime=True``: the simulator steps at
10 Hz on its own, the other nodes keep up or drop frames, as on a robot). Per episode:

1. ``/sim/reset_episode`` (split, episode id): the bridge builds the house, places the robot
   and restarts its clock at 0;
2. after a short pause (the previous frame drains), a ``find_object`` action goal: the planner
   publishes the goal, mapping clears its maps, perception adds the goal to its prompt,
   reasoning publishes the priors; the planner answers each observation once its maps are in;
3. the action's result (the robot stopped) is followed by ``/sim/stop``, or the bridge ends
   the episode at its step budget; ``/sim/episode_metrics`` gives the metrics.

The trajectory comes from ``/odom`` and the decisions from the planner's
``/esc/frontiers/scored``. The planner is restarted when the method changes.
"""

from __future__ import annotations

import contextlib
import math
import os
import sys
import tempfile
import threading
import time
from pathlib import Path
from typing import Any

from esc.eval.failures import classify
from esc.eval.inproc import EvalSettings
from esc.eval.record import EpisodeRecord
from esc.launch import LOCKSTEP_NODES
from esc.perception.sim_detector import noise_parameters
from esc.planner.outcome import StopReason
from esc.sim.config import SimConfig
from esc.sim.episodes import Episode
from esc.sim.metrics import EpisodeEnd, EpisodeResult

EPISODE_TIMEOUT_S = 1800.0
SEND_ATTEMPTS = 3  # find_object goal requests before giving up
SEND_TIMEOUT_S = 10.0  # s: wait for the answer to one
DRAIN_S = 1.0


class RosGraphError(RuntimeError):
    """The graph did not come up or an episode could not be run."""


class RosGraphRunner:
    """Runs episodes through the node graph started here."""

    def __init__(self, settings: EvalSettings, domain_id: int | None = None,
                 log: Any = None, realtime: bool = False, house_profile: str = "small"
                 ) -> None:
        import rclpy
        from nav_msgs.msg import Odometry
        from rclpy.action import ActionClient
        from rclpy.context import Context
        from rclpy.executors import SingleThreadedExecutor
        from rclpy.node import Node
        from rclpy.signals import SignalHandlerOptions
        from std_srvs.srv import Trigger

        from esc import launch
        from esc.ros.qos import sub_qos
        from esc_interfaces.action import FindObject
        from esc_interfaces.msg import EpisodeMetrics, FrontierArray
        from esc_interfaces.srv import ResetEpisode

        self.settings = settings
        self.realtime = realtime
        self.house_profile = house_profile
        self.domain = domain_id if domain_id is not None else 20 + os.getpid() % 150
        self._scratch = tempfile.TemporaryDirectory(prefix="esc-eval-")
        self._params = launch.default_params_file()
        self._log = log if log is not None else open(os.devnull, "w")  # noqa: SIM115
        self.env = self._env()
        self.sup = launch.Supervisor(out=self._log)
        self.method = ""
        self._launch = launch
        for spec in launch.GRAPH:
            if spec.executable != "planner_node":
                self._start(spec, {})
        self.ctx = Context()
        rclpy.init(context=self.ctx, domain_id=self.domain,
                   signal_handler_options=SignalHandlerOptions.NO)
        self.node = Node("esc_eval", context=self.ctx)
        self._find = ActionClient(self.node, FindObject, "find_object")
        self._reset = self.node.create_client(ResetEpisode, "/sim/reset_episode")
        self._stop = self.node.create_client(Trigger, "/sim/stop")
        self._lock = threading.Lock()
        self._metrics: list[Any] = []
        self._odom: dict[int, list[float]] = {}
        self._choices: list[dict[str, Any]] = []
        self.node.create_subscription(EpisodeMetrics, "/sim/episode_metrics",
                                      self._on_metrics, sub_qos("/sim/episode_metrics"))
        self.node.create_subscription(Odometry, "/odom", self._on_odom, sub_qos("/odom"))
        self.node.create_subscription(FrontierArray, "/esc/frontiers/scored", self._on_scored,
                                      sub_qos("/esc/frontiers/scored"))
        self.ex = SingleThreadedExecutor(context=self.ctx)
        self.ex.add_node(self.node)
        self._spin = threading.Thread(target=self._spin_forever, daemon=True)
        self._spin.start()
        self._ResetEpisode, self._Trigger, self._FindObject = ResetEpisode, Trigger, FindObject
        if not self._reset.wait_for_service(timeout_sec=60.0):
            self.close()
            raise RosGraphError("the sim bridge did not come up within 60 s")

    # -- processes ---------------------------------------------------------------------------
    def _env(self) -> dict[str, str]:
        from esc import launch

        env = launch.launch_env(self.domain)
        env.setdefault("ESC_CACHE_DIR", os.environ.get("ESC_CACHE_DIR", ""))
        if not env["ESC_CACHE_DIR"]:
            env.pop("ESC_CACHE_DIR")
        return env

    def _start(self, spec: Any, overrides: dict[str, object]) -> None:
        s = self.settings
        if spec.executable == "sim_bridge_node":
            overrides = {**overrides, "image_width": s.width, "image_height": s.height,
                         "mode": "realtime" if self.realtime else "lockstep",
                         "max_steps": s.planner.max_steps}
            if self.realtime:  # simulated time as fast as the wall clock, if it keeps up
                overrides["rate_hz"] = 1.0 / SimConfig().step_period_s
        if spec.executable == "perception_node":  # the run's noise level and seed
            overrides = {**overrides, **noise_parameters(s.noise)}
        if not self.realtime and spec.executable in LOCKSTEP_NODES:
            overrides = {**overrides, "lockstep": True}
        if not self.realtime and spec.executable == "mapping_node":
            overrides = {**overrides, "detection_timeout_s": 60.0}  # however slow perception
        if spec.executable == "mapping_node" and self.house_profile != "small":
            from esc.sim.house import MAP_ORIGIN_M  # the profile's map window

            ox, oy = MAP_ORIGIN_M[self.house_profile]
            overrides = {**overrides, "origin_x_m": ox, "origin_y_m": oy}
        files = [self._params]
        if overrides:
            files.append(self._launch.write_overrides(spec, overrides,
                                                      Path(self._scratch.name)))
        self.sup.start(spec.name, self._launch.node_argv(spec, files, self.env), self.env)

    def use_method(self, method: str) -> None:
        """Run the planner with ``method`` from the next goal on (restarts it if needed)."""
        if method == self.method:
            return
        for child in [c for c in self.sup.children if c.name == "planner_node"]:
            if child.proc.poll() is None:
                child.proc.send_signal(2)
                try:
                    child.proc.wait(timeout=10)
                except Exception:
                    child.proc.kill()
            self.sup.children.remove(child)
        spec = next(s for s in self._launch.GRAPH if s.executable == "planner_node")
        self._start(spec, {"method": method, "action_space": self.settings.planner.action_space,
                           "approach": self.settings.planner.approach})
        self.method = method
        if not self._find.wait_for_server(timeout_sec=60.0):
            raise RosGraphError("planner_node's find_object action did not come up")

    def send_goal(self, goal: Any, feedback_callback: Any = None) -> Any:
        """Send a ``find_object`` goal and return its handle.

        Right after the planner (re)starts, its answer to the goal request can be lost: the
        server may not have matched this client's response reader yet (rmw logs "failed to
        send response (timeout)"; seen once in CI). The goal is then sent again: the planner
        attaches a goal for the running search to it.
        """
        for attempt in range(SEND_ATTEMPTS):
            future = self._find.send_goal_async(goal, feedback_callback=feedback_callback)
            try:
                return self.wait(future, SEND_TIMEOUT_S, "find_object")
            except RosGraphError:
                if attempt == SEND_ATTEMPTS - 1:
                    raise
                print(f"esc eval: no answer to the find_object goal within "
                      f"{SEND_TIMEOUT_S:g} s; sending it again", file=self._log, flush=True)
        raise AssertionError("unreachable")

    def close(self) -> None:
        """Stop the graph and this runner's node."""
        self.ctx.try_shutdown()
        self._spin.join(timeout=2.0)  # no executor call may outlive the context
        with contextlib.suppress(Exception):
            self.ex.shutdown(timeout_sec=1.0)
        with contextlib.suppress(Exception):
            self.node.destroy_node()
        self.sup.stop()
        self._scratch.cleanup()

    def _spin_forever(self) -> None:
        while self.ctx.ok():
            try:
                self.ex.spin_once(timeout_sec=0.1)
            except Exception:
                return

    # -- callbacks ---------------------------------------------------------------------------
    def _on_metrics(self, msg: Any) -> None:
        with self._lock:
            self._metrics.append(msg)

    def _on_odom(self, msg: Any) -> None:
        from esc.ros import convert

        stamp = convert.time_to_ns(msg.header.stamp)
        with self._lock:
            self._odom.setdefault(stamp, [round(v, 4) for v in convert.odometry_to_pose2d(msg)])

    def _on_scored(self, msg: Any) -> None:
        if not msg.method or not msg.has_choice:
            return
        f = msg.frontiers[msg.chosen_id]
        with self._lock:
            self._choices.append({"x": f.position.x, "y": f.position.y,
                                  "loss": float(f.total_loss),
                                  "rules": dict(zip(msg.rule_names,
                                                    (float(v) for v in f.rule_losses),
                                                    strict=True))})

    # -- an episode --------------------------------------------------------------------------
    def reset_episode(self, split: str, episode_id: str) -> None:
        """Put the simulator at the start of ``split``/``episode_id`` (RosGraphError when
        it refuses or does not answer); forget the previous episode's metrics, poses and
        choices."""
        with self._lock:
            self._metrics.clear()
            self._odom.clear()
            self._choices.clear()
        req = self._ResetEpisode.Request()
        req.split, req.episode_id = split, episode_id
        resp = self.wait(self._reset.call_async(req), 120.0, "reset_episode")
        if not resp.success:
            raise RosGraphError(f"reset_episode refused: {resp.message}")

    def stop_episode(self, timeout_s: float = 30.0) -> Any:
        """End the episode now (``/sim/stop``) and return the simulator's metrics message
        (None when none came within ``timeout_s``)."""
        self.wait(self._stop.call_async(self._Trigger.Request()), timeout_s, "sim stop")
        end = time.monotonic() + timeout_s
        while not self._metrics and time.monotonic() < end:
            time.sleep(0.02)
        with self._lock:
            return self._metrics[-1] if self._metrics else None

    def wait(self, future: Any, timeout_s: float, what: str) -> Any:
        """The result of an rclpy ``future`` (this runner's thread spins it); RosGraphError
        naming ``what`` after ``timeout_s``."""
        end = time.monotonic() + timeout_s
        while not future.done():
            if time.monotonic() > end:
                raise RosGraphError(f"{what}: no answer within {timeout_s:.0f} s")
            time.sleep(0.01)
        return future.result()

    def run(self, ep: Episode, method: str, split: str = "") -> dict[str, Any]:
        """Run one episode through the graph; return its record."""
        t0 = time.perf_counter()
        self.use_method(method)
        self.reset_episode(split, ep.episode_id)
        if not self.realtime:  # the previous episode's last frame drains (realtime: the
            time.sleep(DRAIN_S)  # simulator is stepping already, every second counts)
        with self._lock:  # observations of the reset belong to the episode
            self._choices.clear()
        goal = self._FindObject.Goal()
        goal.object_name = ep.goal
        handle = self.send_goal(goal)
        if not handle.accepted:
            raise RosGraphError(f"find_object refused the goal {ep.goal!r}")
        result_future = handle.get_result_async()
        end = time.monotonic() + EPISODE_TIMEOUT_S
        while not result_future.done() and not self._metrics:
            if time.monotonic() > end:
                raise RosGraphError(f"episode {ep.episode_id} ran over {EPISODE_TIMEOUT_S} s")
            time.sleep(0.02)
        if not self._metrics:  # the robot stopped: tell the simulator
            self.stop_episode()
        else:
            self.wait(handle.cancel_goal_async(), 30.0, "cancel find_object")
        if not self._metrics:
            raise RosGraphError("no episode metrics from the sim bridge")
        res = result_future.result().result if result_future.done() else None
        if res is None:
            deadline = time.monotonic() + 10.0
            while not result_future.done() and time.monotonic() < deadline:
                time.sleep(0.02)
            res = result_future.result().result if result_future.done() else None
        m = self._metrics[-1]
        with self._lock:
            trajectory = [self._odom[k] for k in sorted(self._odom)]
            choices = list(self._choices)
        result = EpisodeResult(
            bool(m.success), float(m.spl), float(m.softspl), float(m.d0_m),
            float(m.distance_to_goal_m), float(m.path_length_m), int(m.steps),
            m.reason == EpisodeEnd.STOPPED, bool(m.goal_ever_in_view), bool(m.stuck),
            [d if d < 1e8 else math.inf for d in m.frontier_distances_m],
            frontier_object_distances_m=None)  # not in the EpisodeMetrics message
        rec = EpisodeRecord(
            ep.episode_id, split, method, ep.house_seed, ep.house_profile, ep.goal, result,
            bool(res.goal_detected) if res is not None else False,
            ([res.goal_position.x, res.goal_position.y]
             if res is not None and res.goal_detected else None),
            (StopReason.STEP_BUDGET if m.reason == EpisodeEnd.MAX_STEPS or res is None
             else StopReason(res.reason)),
            chosen_frontiers=choices, trajectory=trajectory,
            graph="ros-realtime" if self.realtime else "ros-lockstep",
            wall_s=round(time.perf_counter() - t0, 3))
        out = rec.as_dict()
        out["failure"] = rec.failure = classify(out, ep.house())
        return out


def main() -> int:  # pragma: no cover - manual check
    """Run the first smoke episode through the graph and print its record."""
    from esc.sim.episodes import load_split

    runner = RosGraphRunner(EvalSettings(), log=sys.stdout)
    try:
        ep = load_split("smoke")[0]
        print(runner.run(ep, "esc", "smoke"))
    finally:
        runner.close()
    return 0
