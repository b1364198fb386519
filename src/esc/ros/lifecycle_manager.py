"""Bring managed nodes up and down over their lifecycle services (as nav2_lifecycle_manager).

:class:`LifecycleDriver` calls other nodes' ``get_state`` and ``change_state`` services from a
node that something else spins (``esc launch``'s own node, or the manager node's executor),
following :func:`esc.lifecycle_plan.plan`. :class:`LifecycleManagerNode` is the
``lifecycle_manager`` executable of esc_bringup, which ``ros2 launch esc_bringup
esc.launch.py`` starts beside nodes that wait unconfigured (``autostart:=false`` on each):

* ``autostart`` true: it brings every node of ``node_names`` up as soon as its services answer;
* ``~/startup``, ``~/pause``, ``~/resume``, ``~/reset`` (``std_srvs/srv/Trigger``): all nodes
  to active, inactive, active, unconfigured; ``~/is_active`` says whether all are active;
* every ``check_period_s`` it asks each node its state (the part of Nav2's bond this graph
  needs): a node that stops answering is reported once, and when it answers again (restarted
  by a launcher's respawn, so unconfigured) it is brought back to where the others are. A
  state set by hand with ``ros2 lifecycle set`` on a node that kept answering is left alone.
"""

from __future__ import annotations

import threading
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from typing import Any

from lifecycle_msgs.msg import State, Transition
from lifecycle_msgs.srv import ChangeState, GetState
from rclpy.callback_groups import MutuallyExclusiveCallbackGroup, ReentrantCallbackGroup
from rclpy.node import Node
from std_srvs.srv import Trigger

from esc.lifecycle_plan import LifecyclePlanError, ManagerConfig, plan
from esc.ros.guard import GuardedNode
from esc.ros.params import declare_config

STATE_NAMES = {State.PRIMARY_STATE_UNCONFIGURED: "unconfigured",
               State.PRIMARY_STATE_INACTIVE: "inactive",
               State.PRIMARY_STATE_ACTIVE: "active",
               State.PRIMARY_STATE_FINALIZED: "finalized"}
TRANSITION_IDS = {"configure": Transition.TRANSITION_CONFIGURE,
                  "activate": Transition.TRANSITION_ACTIVATE,
                  "deactivate": Transition.TRANSITION_DEACTIVATE,
                  "cleanup": Transition.TRANSITION_CLEANUP}
STATE_QUERY_S = 2.0  # s: how long one get_state call may take before the node counts as silent
WAIT_SLICE_S = 0.1  # s: how often a wait for an answer checks whether to give up
ANSWER_POLL_S = 2.0  # s: a transition without answer this long is checked with get_state
END_STATE = {"configure": "inactive", "activate": "active", "deactivate": "inactive",
             "cleanup": "unconfigured"}


@dataclass
class Step:
    """One transition taken: which node, which transition, whether it succeeded, how long."""

    node: str
    transition: str
    ok: bool
    seconds: float
    answered: bool = True  # False: no answer within the transition timeout


@dataclass
class DriveResult:
    """The outcome of :meth:`LifecycleDriver.drive`."""

    ok: bool
    goal: str
    steps: list[Step] = field(default_factory=list)
    error: str = ""  # one line: which node, which transition, why
    failed_node: str = ""

    def timings(self) -> dict[str, dict[str, float]]:
        """Seconds per transition per node, e.g. ``{"planner_node": {"configure": 0.4}}``."""
        out: dict[str, dict[str, float]] = {}
        for s in self.steps:
            out.setdefault(s.node, {})[s.transition] = round(s.seconds, 3)
        return out


def _service_base(name: str) -> str:
    """``/planner_node`` for ``planner_node`` (a namespaced ``/ns/node`` is kept)."""
    return "/" + name.strip("/")


class LifecycleDriver:
    """Transitions of other nodes, called from a thread that is not spinning ``node``.

    :param node: the node that owns the service clients; another thread spins it.
    :param names: the managed nodes, in bring-up order.
    :param callback_group: for the clients (the responses must be taken while a caller
        waits: a reentrant group, or an executor thread of their own).
    """

    def __init__(self, node: Node, names: Sequence[str],
                 callback_group: Any | None = None,
                 abort: Callable[[], bool] | None = None) -> None:
        self.node = node
        # Checked every WAIT_SLICE_S while waiting for an answer: True (the process is
        # stopping) gives up at once, so a stop never waits on a node's long configure.
        self.abort = abort or (lambda: not node.context.ok())
        self._stop: Callable[[], bool] | None = None  # the running drive's
        self.names = [n.strip("/") for n in names]
        group = callback_group or ReentrantCallbackGroup()
        self._get = {n: node.create_client(GetState, f"{_service_base(n)}/get_state",
                                           callback_group=group) for n in self.names}
        self._change = {n: node.create_client(ChangeState, f"{_service_base(n)}/change_state",
                                              callback_group=group) for n in self.names}

    def _wait(self, done: threading.Event, timeout_s: float) -> bool:
        end = time.monotonic() + timeout_s
        while not done.is_set():
            left = end - time.monotonic()
            if left <= 0 or self._giving_up():
                return False
            done.wait(min(WAIT_SLICE_S, left))
        return True

    def _giving_up(self) -> bool:
        return self.abort() or (self._stop is not None and self._stop())

    def _call(self, client: Any, request: Any, timeout_s: float) -> Any | None:
        done = threading.Event()
        future = client.call_async(request)
        future.add_done_callback(lambda _f: done.set())
        if not self._wait(done, timeout_s):
            client.remove_pending_request(future)
            return None
        return future.result()

    def wait_for_services(self, names: Sequence[str], timeout_s: float,
                          stop: Callable[[], bool] | None = None) -> list[str]:
        """Wait until every node of ``names`` offers its lifecycle services.

        :param stop: checked while waiting; True gives up at once.
        :return: the nodes still without them after ``timeout_s``.
        """
        end = time.monotonic() + timeout_s
        missing = list(names)
        while missing:
            missing = [n for n in missing if not (self._get[n].service_is_ready()
                                                  and self._change[n].service_is_ready())]
            if not missing or time.monotonic() >= end or (stop is not None and stop()) or \
                    self._giving_up():
                break
            time.sleep(0.05)
        return missing

    def state(self, name: str, timeout_s: float = STATE_QUERY_S) -> str | None:
        """The node's state (``unconfigured``, ``inactive``, ``active``, ``finalized``, or a
        transition state's label), or None when it does not answer in ``timeout_s``."""
        client = self._get[name.strip("/")]
        if not client.service_is_ready():
            return None
        res = self._call(client, GetState.Request(), timeout_s)
        if res is None:
            return None
        return STATE_NAMES.get(res.current_state.id, res.current_state.label or "unknown")

    def change(self, name: str, transition: str, timeout_s: float) -> bool | None:
        """Ask for one transition; True or False as the node answers, None without answer."""
        req = ChangeState.Request()
        req.transition.id = TRANSITION_IDS[transition]
        res = self._call(self._change[name.strip("/")], req, timeout_s)
        return None if res is None else bool(res.success)

    def drive(self, goal: str, names: Sequence[str] | None = None, *, service_wait_s: float,
              transition_timeout_s: float, stop: Callable[[], bool] | None = None,
              on_step: Callable[[Step], None] | None = None) -> DriveResult:
        """Take ``names`` (all managed nodes by default) to ``goal``; stop at the first
        failed transition (the nodes after it keep their state, as nav2_lifecycle_manager).

        The configure transitions of all nodes run at once (each loads its own models and
        none depends on another's); every other transition runs node by node, in order.

        :param stop: checked between steps; True ends the drive (not ok, error "stopped").
        :param on_step: called after each transition.
        """
        self._stop = stop
        try:
            return self._drive(goal, [n.strip("/") for n in (names or self.names)],
                               service_wait_s, transition_timeout_s, stop, on_step)
        finally:
            self._stop = None

    def _drive(self, goal: str, names: list[str], service_wait_s: float,
               transition_timeout_s: float, stop: Callable[[], bool] | None,
               on_step: Callable[[Step], None] | None) -> DriveResult:
        result = DriveResult(ok=False, goal=goal)
        missing = self.wait_for_services(names, service_wait_s, stop)
        if self.abort() or (stop is not None and stop()):
            result.error = "stopped"
            return result
        if missing:
            result.error = (f"{', '.join(missing)}: no lifecycle services after "
                            f"{service_wait_s:g} s (not started, or not a managed node)")
            result.failed_node = missing[0]
            return result
        states: dict[str, str] = {}
        # A service can show as ready before its answers can reach us (DDS matches the
        # request and the response topics one after the other; seen here as a first
        # get_state without answer): ask again until the wait is over.
        deadline = time.monotonic() + max(service_wait_s, STATE_QUERY_S)
        for n in names:
            s = self.state(n)
            while s is None and time.monotonic() < deadline and not self._giving_up():
                s = self.state(n)
            if s is None:
                if self._giving_up():
                    result.error = "stopped"
                    return result
                result.error, result.failed_node = f"{n}: does not answer get_state", n
                return result
            states[n] = s
        try:
            steps = plan(states, names, goal)
        except LifecyclePlanError as exc:
            result.error = str(exc)
            result.failed_node = str(exc).partition(":")[0]
            return result
        i = 0
        while i < len(steps):
            if stop is not None and stop():
                result.error = "stopped"
                return result
            transition = steps[i][1]
            batch = [steps[i]]
            if transition == "configure":
                while i + len(batch) < len(steps) and steps[i + len(batch)][1] == "configure":
                    batch.append(steps[i + len(batch)])
            for step in self._run_batch(batch, transition_timeout_s):
                if self.abort() or (stop is not None and stop()):
                    result.error = "stopped"  # not the node's failure: we are stopping
                    return result
                result.steps.append(step)
                if on_step is not None:
                    on_step(step)
                if not step.ok and not result.error:
                    result.failed_node = step.node
                    result.error = (f"{step.node}: {step.transition} failed (its log says "
                                    "why)" if step.answered else
                                    f"{step.node}: {step.transition} did not finish in "
                                    f"{transition_timeout_s:g} s")
            if result.error:
                return result
            i += len(batch)
        result.ok = True
        return result

    def _run_batch(self, batch: Sequence[tuple[str, str]], timeout_s: float) -> list[Step]:
        """Send every transition of ``batch`` at once and wait for all the answers."""
        started = time.monotonic()
        pending: list[tuple[str, str, Any, threading.Event, list[float]]] = []
        for name, transition in batch:
            req = ChangeState.Request()
            req.transition.id = TRANSITION_IDS[transition]
            done, at = threading.Event(), [0.0]

            def finished(_f: Any, done: threading.Event = done, at: list[float] = at) -> None:
                at[0] = time.monotonic()
                done.set()

            future = self._change[name].call_async(req)
            future.add_done_callback(finished)
            pending.append((name, transition, future, done, at))
        steps = []
        for name, transition, future, done, at in pending:
            reached = False
            while True:
                left = started + timeout_s - time.monotonic()
                if left <= 0 or self._giving_up():
                    break
                if self._wait(done, min(ANSWER_POLL_S, left)):
                    break
                # No answer yet: a node busy configuring answers get_state only afterwards,
                # but an answer lost in discovery (as above) would never come: the state the
                # node reached says what happened.
                reached = self.state(name, timeout_s=ANSWER_POLL_S) == END_STATE[transition]
                if reached:
                    break
            if done.is_set():
                res = future.result()
                steps.append(Step(name, transition, bool(res is not None and res.success),
                                  at[0] - started))
            else:
                self._change[name].remove_pending_request(future)
                steps.append(Step(name, transition, reached, time.monotonic() - started,
                                  answered=reached))
        return steps


class LifecycleManagerNode(GuardedNode):
    """``lifecycle_manager``: brings the managed nodes up, offers startup/pause/resume/reset,
    and watches their states (module docstring)."""

    executor_threads = 3  # a service or check waits on answers another thread takes

    def __init__(self, **kwargs: Any) -> None:
        super().__init__("lifecycle_manager", **kwargs)
        self.config = declare_config(self, ManagerConfig)
        if not self.config.node_names:
            raise ValueError("node_names is empty: name the nodes to manage")
        self._client_group = ReentrantCallbackGroup()
        self._work_group = MutuallyExclusiveCallbackGroup()  # one operation at a time
        self._closing = False
        self.driver = LifecycleDriver(self, self.config.node_names, self._client_group,
                                      abort=lambda: self._closing or not self.context.ok())
        self.goal: str | None = None  # what the nodes were last brought to (None: not yet)
        self.last: DriveResult | None = None
        self._silent: set[str] = set()  # answered once, then stopped answering
        self._known: set[str] = set()  # answered at least once
        for name, goal in (("startup", "active"), ("pause", "inactive"),
                           ("resume", "active"), ("reset", "unconfigured")):
            self.create_service(Trigger, f"~/{name}", self._on_trigger(goal),
                                callback_group=self._work_group)
        self.create_service(Trigger, "~/is_active", self._is_active,
                            callback_group=self._client_group)
        self._once: Any = None
        if self.config.autostart:
            self._once = self.create_timer(0.0, self._autostart, callback_group=self._work_group)
        if self.config.check_period_s > 0:
            self.create_timer(self.config.check_period_s, self._check,
                              callback_group=self._work_group)
        self.get_logger().info(
            f"managing {', '.join(self.config.node_names)}"
            f"{'; bringing them up' if self.config.autostart else '; call ~/startup'}")

    def _autostart(self) -> None:
        self.destroy_timer(self._once)
        self._bring("active")

    def _bring(self, goal: str) -> DriveResult:
        log = self.get_logger()
        start = time.monotonic()
        res = self.driver.drive(goal, service_wait_s=self.config.service_wait_s,
                                transition_timeout_s=self.config.transition_timeout_s,
                                stop=lambda: self._closing or not self.context.ok())
        self.goal, self.last = goal, res
        if res.ok:
            took = ", ".join(f"{n} {'+'.join(f'{t} {s:.1f} s' for t, s in ts.items())}"
                             for n, ts in res.timings().items()) or "nothing to do"
            log.info(f"all {goal} in {time.monotonic() - start:.1f} s ({took})")
        elif res.error != "stopped":
            log.error(f"could not bring the nodes to {goal}: {res.error}")
        return res

    def _on_trigger(self, goal: str) -> Callable[[Any, Any], Any]:
        def handle(_req: Any, res: Any) -> Any:
            out = self._bring(goal)
            res.success, res.message = out.ok, (f"all {goal}" if out.ok else out.error)
            return res

        handle.__name__ = f"to_{goal}"
        return handle

    def _is_active(self, _req: Any, res: Any) -> Any:
        states = {n: self.driver.state(n) for n in self.driver.names}
        res.success = all(s == "active" for s in states.values())
        res.message = ", ".join(f"{n}={s or 'silent'}" for n, s in states.items())
        return res

    def _check(self) -> None:
        """Report nodes that stopped answering; bring a restarted one back to the goal."""
        log = self.get_logger()
        for name in self.driver.names:
            if self._closing or not self.context.ok():
                return
            state = self.driver.state(name)
            if state is None:
                if name in self._known and name not in self._silent:
                    self._silent.add(name)
                    log.warning(f"{name} does not answer (its process stopped?)")
                continue  # (one that never answered is still starting: nothing to say)
            self._known.add(name)
            if name not in self._silent:
                continue  # a state set by hand (`ros2 lifecycle set`) is the operator's
            log.info(f"{name} answers again ({state})")
            if self.goal is not None and self.goal != state and state in STATE_NAMES.values() \
                    and state != "finalized" and self.last is not None and self.last.ok:
                log.warning(f"{name} is {state}, the others {self.goal}: bringing it there")
                res = self.driver.drive(self.goal, [name],
                                        service_wait_s=self.config.service_wait_s,
                                        transition_timeout_s=self.config.transition_timeout_s,
                                        stop=lambda: self._closing or not self.context.ok())
                if not res.ok:
                    if res.error != "stopped":
                        log.error(f"could not bring {name} to {self.goal}: {res.error}")
                    continue  # still counted as lost: tried again at the next check
            self._silent.discard(name)

    def destroy_node(self) -> None:
        """Stop any drive in progress at its next step, then destroy the node."""
        self._closing = True
        super().destroy_node()
