"""What a bench needs before its first run, checked before it starts anything.

A bench that loops over launches (``esc bench stop``, ``fuzz``, ``faults``, ``soak``,
``latency``, ``graph``) used to find a missing piece only when a run reached it: ``esc bench
stop --runs 6`` under a shell without the virtualenv's ``bin`` on ``PATH`` ran two ``esc
launch`` stops, then failed with "ros2 launch runs need the ros2 command" (issue 31). These
checks refuse at once, with what to do.
"""

from __future__ import annotations

import importlib.util
import os
import shutil

from esc.commands import UserError

SETUP_HINT = "run `make setup`, then `source scripts/env.sh` in this shell"


def need_graph(env: dict[str, str] | None = None, *, manager: bool = False) -> None:
    """The graph's node executables are in the ament index (and rclpy imports), as
    ``esc launch`` will look them up.

    :param manager: also esc_bringup's ``lifecycle_manager`` (``ros2 launch`` starts it).
    :raises UserError: naming the first one missing and the fix.
    """
    from esc import ament, launch

    if importlib.util.find_spec("rclpy") is None:
        raise UserError(f"rclpy is not importable: {SETUP_HINT}")
    specs = [*launch.GRAPH, *((launch.MANAGER,) if manager else ())]
    for spec in specs:
        try:
            ament.executable(spec.package, spec.executable, env)
        except ament.NotInstalledError as exc:
            raise UserError(f"{exc}: the workspace is not built or not sourced; "
                            f"{SETUP_HINT}") from None


def need_ros2(env: dict[str, str] | None = None) -> str:
    """The ``ros2`` command on ``PATH`` (ros2cli with ``ros2 launch``); its path.

    :raises UserError: no ``ros2`` command, with the fix.
    """
    path = (env if env is not None else os.environ).get("PATH")
    ros2 = shutil.which("ros2", path=path)
    if ros2 is None:
        raise UserError("ros2 launch runs need the ros2 command (make setup builds it from "
                        f"../shared/vendor when there is no system ROS): {SETUP_HINT}; or "
                        "use --launchers esc")
    return ros2


def need_psutil(command: str) -> None:
    """psutil imports (the benches read process trees and memory with it).

    :raises UserError: it does not, with the fix.
    """
    if importlib.util.find_spec("psutil") is None:
        raise UserError(f"{command} needs psutil: {SETUP_HINT}")


# The highest ROS_DOMAIN_ID: the RTPS port rule (7400 + 250 x domain + offsets) leaves the
# 16-bit port range above it; Fast DDS refuses it ("Calculated port number is too high") and
# the node exits 1 (docs.ros.org, Concepts > The ROS_DOMAIN_ID).
MAX_DOMAIN_ID = 232


def need_domains(first: int, count: int, option: str = "--domain-id") -> None:
    """``count`` runs take the ROS domains ``first`` ... ``first + count - 1``: all valid.

    ``esc bench fuzz --domain-id 230 --seeds 16-19`` once gave its fourth run domain 233: the
    launcher's nodes exited at once with Fast DDS's port error (issue 31).

    :raises UserError: naming the domains and the range.
    """
    last = first + max(count, 1) - 1
    if first < 0 or last > MAX_DOMAIN_ID:
        span = f"{first}" if count <= 1 else f"{first}-{last} ({count} runs, one domain each)"
        raise UserError(f"{option} {first}: the runs would use ROS domain {span}; a ROS "
                        f"domain id is 0-{MAX_DOMAIN_ID}")
