"""The planner as a client of Nav2's ``NavigateToPose`` action (``drive: navigate_to_pose``).

explore_lite and most exploration stacks hand their goals to bt_navigator this way: the
action's result, not a pose threshold of their own, says what happens next. :class:`Nav2Client`
keeps one goal active at a time:

* :meth:`send` sends a target (a frontier, an in-place heading, the goal's approach pose); a
  goal still active is canceled first. Until the server is up, the newest target waits and
  ``/esc/status`` says so once.
* The result of the *current* goal becomes an outcome, taken by the planner at its next step
  (:meth:`take_outcome`): ``succeeded``, ``aborted`` (also a goal the server rejected) or
  ``canceled`` by another client. Results of goals this client replaced or canceled itself
  are dropped.
* Feedback keeps :attr:`distance_remaining_m` and :attr:`recoveries` (for ``find_object``'s
  feedback and the status line).

Everything runs in the node's executor thread (the callbacks of rclpy's ``ActionClient``).
"""

from __future__ import annotations

import math
from typing import Any

NAV2_MISSING = ("drive navigate_to_pose needs nav2_msgs (a ROS 2 install's ros-jazzy-nav2-msgs, "
                "or `make setup` with ../shared/vendor, which builds its NavigateToPose action)")


class Nav2Client:
    """One ``NavigateToPose`` goal at a time for a node.

    :param node: the planner node (its executor runs the callbacks, its status reports).
    :param action: the action server's name (``navigate_to_pose``).
    :param behavior_tree: the behavior tree each goal asks for ("" = the server's default).
    :param frame: the frame of the goals (``map``).
    :raises ValueError: nav2_msgs is not installed (one line: what to install).
    """

    def __init__(self, node: Any, action: str, behavior_tree: str, frame: str) -> None:
        try:
            from nav2_msgs.action import NavigateToPose
        except ImportError:
            raise ValueError(NAV2_MISSING) from None
        from rclpy.action import ActionClient

        self._node = node
        self._type = NavigateToPose
        self._client = ActionClient(node, NavigateToPose, action)
        self.action = action
        self.behavior_tree = behavior_tree
        self.frame = frame
        self._seq = 0  # the current goal's number; results of older ones are dropped
        self._handle: Any = None
        self._pending: tuple[Any, str] | None = None  # (pose, phase) waiting for the server
        self._outcome: tuple[str, str] | None = None
        self._waiting_said = False
        self.distance_remaining_m = math.nan
        self.recoveries = 0
        self.sent = 0
        self.results: dict[str, int] = {}  # outcome counts, for the summary
        node.create_timer(0.5, self._retry)

    # -- sending -----------------------------------------------------------------------------
    def send(self, pose: Any, phase: str) -> None:
        """Send ``pose`` (a ``PoseStamped`` in :attr:`frame`) as the new goal."""
        self.cancel()
        self._outcome = None
        self._pending = (pose, phase)
        self._retry()

    def _retry(self) -> None:
        if self._pending is None:
            return
        if not self._client.server_is_ready():
            if not self._waiting_said:
                self._waiting_said = True
                self._node.status.warn(f"waiting for the NavigateToPose server "
                                       f"{self.action!r}", phase="waiting_nav2")
            return
        if self._waiting_said:
            self._waiting_said = False
            self._node.status.ok(f"NavigateToPose server {self.action!r} is up")
        pose, _phase = self._pending
        self._pending = None
        goal = self._type.Goal()
        goal.pose = pose
        goal.behavior_tree = self.behavior_tree
        self._seq += 1
        seq = self._seq
        self.sent += 1
        self.distance_remaining_m = math.nan
        fut = self._client.send_goal_async(
            goal, feedback_callback=lambda fb, seq=seq: self._on_feedback(seq, fb))
        fut.add_done_callback(lambda f, seq=seq: self._on_sent(seq, f))

    def cancel(self) -> None:
        """Cancel the active goal, if any (its result is then dropped)."""
        self._pending = None
        self._seq += 1  # whatever comes back for the old goal is not ours to act on
        handle, self._handle = self._handle, None
        if handle is not None:
            handle.cancel_goal_async()

    # -- results -----------------------------------------------------------------------------
    def _on_sent(self, seq: int, fut: Any) -> None:
        handle = fut.result()
        if seq != self._seq:  # replaced while the request was on its way
            if handle.accepted:
                handle.cancel_goal_async()
            return
        if not handle.accepted:
            self._set("aborted", " (the server rejected the goal)")
            return
        self._handle = handle
        handle.get_result_async().add_done_callback(lambda f, seq=seq: self._on_result(seq, f))

    def _on_result(self, seq: int, fut: Any) -> None:
        from action_msgs.msg import GoalStatus

        if seq != self._seq:
            return
        self._handle = None
        res = fut.result()
        code = getattr(res.result, "error_code", 0)
        msg = getattr(res.result, "error_msg", "")
        detail = f" (error {code}: {msg})" if code or msg else ""
        if res.status == GoalStatus.STATUS_SUCCEEDED:
            self._set("succeeded", "")
        elif res.status == GoalStatus.STATUS_ABORTED:
            self._set("aborted", detail)
        elif res.status == GoalStatus.STATUS_CANCELED:
            self._set("canceled", detail)
        else:
            self._set("aborted", f" (status {res.status})")

    def _set(self, kind: str, detail: str) -> None:
        self._outcome = (kind, detail)
        self.results[kind] = self.results.get(kind, 0) + 1

    def _on_feedback(self, seq: int, msg: Any) -> None:
        if seq != self._seq:
            return
        fb = msg.feedback
        self.distance_remaining_m = float(fb.distance_remaining)
        self.recoveries = int(fb.number_of_recoveries)

    def take_outcome(self) -> tuple[str, str] | None:
        """The current goal's outcome once (``(kind, detail)``), or None."""
        out, self._outcome = self._outcome, None
        return out

    @property
    def active(self) -> bool:
        """A goal is on its way or being driven."""
        return self._handle is not None or self._pending is not None

    def destroy(self) -> None:
        """Cancel the active goal and destroy the action client (a lifecycle cleanup)."""
        self.cancel()
        self._client.destroy()
