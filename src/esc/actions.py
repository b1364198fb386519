"""The benchmark's discrete action space (Habitat ObjectNav; paper section 4.1).

The paper's agent chooses one of ``{MoveForward, RotateRight, RotateLeft, LookUp, LookDown,
Stop}`` at each of its 500 steps: a 0.25 m step forward, a 30 degree turn, a 30 degree tilt of
the camera, or STOP. :class:`NavAction` numbers them as ``esc_interfaces/msg/NavAction`` does
on ``/esc/action``. The continuous interface (``geometry_msgs/Twist`` on ``/cmd_vel``, one
control step of at most 0.25 m and 30 degrees) is the robot's; ``action_space`` chooses.
"""

from __future__ import annotations

import math
from enum import IntEnum

ACTION_SPACES = ("discrete", "continuous")


class NavAction(IntEnum):
    """One discrete action (values as in ``esc_interfaces/msg/NavAction``)."""

    STOP = 0
    MOVE_FORWARD = 1
    TURN_LEFT = 2  # counter-clockwise seen from above (+yaw)
    TURN_RIGHT = 3
    LOOK_UP = 4  # the camera tilts up (its pitch below the horizon decreases)
    LOOK_DOWN = 5

    @classmethod
    def parse(cls, value: int | str) -> NavAction:
        """An action from its number or its name (``move_forward``, ``MOVE_FORWARD``).

        :raises ValueError: for anything else, naming the valid ones.
        """
        try:
            if isinstance(value, str) and not value.strip().lstrip("-").isdigit():
                return cls[value.strip().upper()]
            return cls(int(value))
        except (KeyError, ValueError):
            names = ", ".join(f"{a.value} {a.name}" for a in cls)
            raise ValueError(f"unknown action {value!r}; the actions are {names}") from None


def velocity_command(forward_m: float, turn_rad: float, period_s: float,
                     max_linear_mps: float, max_angular_dps: float) -> tuple[float, float]:
    """One continuous control step as the velocity held for ``period_s`` (s): forward speed
    (m/s) and turn rate (rad/s, counter-clockwise), each clipped to its limit.

    >>> velocity_command(0.25, -0.5, 0.5, max_linear_mps=0.3, max_angular_dps=90.0)
    (0.3, -1.0)
    """
    vmax, wmax = max_linear_mps, math.radians(max_angular_dps)
    return (max(-vmax, min(vmax, forward_m / period_s)),
            max(-wmax, min(wmax, turn_rad / period_s)))
