"""How long a node's clean-up takes, and holds the interpreter, when its subscribers are gone.

The experiment behind docs/reliability.md (issue 31): does Fast DDS's shared-memory transport
block a node's teardown on peers that have stopped or died? A publisher node (160x120 rgb8
images at 30 Hz, reliable and best-effort, a latched topic, ``--extra`` more latched
publishers, 10 subscriptions and 4 services) talks to three subscriber processes for 4 s;
then the subscribers are left alone (``none``), stopped (``stop``, SIGSTOP), killed (``kill``)
or interrupted (``int``), and the publisher times each phase of its clean-up while a probe
thread measures the longest time it waited for the interpreter (a phase stuck in C with the
GIL held shows there).

    source scripts/env.sh
    ROS_DOMAIN_ID=207 python scripts/shm_teardown.py --mode kill --extra 30
"""

from __future__ import annotations

import argparse
import contextlib
import os
import signal
import subprocess
import sys
import threading
import time

MODES = ("none", "stop", "kill", "int")


def _subscriber() -> None:
    import rclpy
    from rclpy.node import Node
    from rclpy.qos import DurabilityPolicy, QoSProfile, qos_profile_sensor_data
    from sensor_msgs.msg import Image
    from std_msgs.msg import String

    rclpy.init()
    node = Node(f"shm_sub_{os.getpid()}")
    latched = QoSProfile(depth=1, durability=DurabilityPolicy.TRANSIENT_LOCAL)
    node.create_subscription(Image, "shm_img", lambda m: None, 10)
    node.create_subscription(Image, "shm_img_be", lambda m: None, qos_profile_sensor_data)
    node.create_subscription(String, "shm_latched", lambda m: None, latched)
    with contextlib.suppress(BaseException):  # any stop ends the subscriber
        rclpy.spin(node)
    os._exit(0)


def _publisher(mode: str, extra: int) -> dict[str, float]:
    import rclpy
    from rclpy.executors import SingleThreadedExecutor
    from rclpy.node import Node
    from rclpy.qos import DurabilityPolicy, QoSProfile, qos_profile_sensor_data
    from sensor_msgs.msg import Image
    from std_msgs.msg import String
    from std_srvs.srv import Trigger

    subs = [subprocess.Popen([sys.executable, __file__, "--subscriber"]) for _ in range(3)]
    rclpy.init()
    node = Node("shm_pub")
    latched = QoSProfile(depth=1, durability=DurabilityPolicy.TRANSIENT_LOCAL)
    reliable = node.create_publisher(Image, "shm_img", 10)
    best_effort = node.create_publisher(Image, "shm_img_be", qos_profile_sensor_data)
    node.create_publisher(String, "shm_latched", latched).publish(String(data="x"))
    for i in range(extra):
        node.create_publisher(String, f"shm_extra_{i}", latched)
    for i in range(10):
        node.create_subscription(String, f"shm_in_{i}", lambda m: None, 10)
    for i in range(4):
        node.create_service(Trigger, f"shm_srv_{i}", lambda req, res: res)
    img = Image(width=160, height=120, encoding="rgb8", step=480, data=bytes(160 * 120 * 3))

    def tick() -> None:
        reliable.publish(img)
        best_effort.publish(img)

    node.create_timer(1 / 30, tick)
    ex = SingleThreadedExecutor()
    ex.add_node(node)

    def spin_for(seconds: float) -> None:
        end = time.monotonic() + seconds
        while time.monotonic() < end:
            ex.spin_once(timeout_sec=0.05)

    spin_for(4.0)
    matched = reliable.get_subscription_count()
    sig = {"stop": signal.SIGSTOP, "kill": signal.SIGKILL, "int": signal.SIGINT}.get(mode)
    if sig is not None:
        for s in subs:
            s.send_signal(sig)
    if mode == "kill":
        for s in subs:
            s.wait()
    spin_for(0.3)
    longest = [0.0]
    probing = [True]

    def probe() -> None:
        last = time.monotonic()
        while probing[0]:
            time.sleep(0.005)
            now = time.monotonic()
            longest[0] = max(longest[0], now - last)
            last = now

    thread = threading.Thread(target=probe, daemon=True)
    thread.start()
    marks = [("executor shutdown", time.monotonic())]
    ex.shutdown(timeout_sec=1.0)
    marks.append(("destroy_node", time.monotonic()))
    node.destroy_node()
    marks.append(("rclpy.try_shutdown", time.monotonic()))
    rclpy.try_shutdown()
    marks.append(("context destroy", time.monotonic()))
    rclpy.get_default_context().destroy()
    marks.append(("end", time.monotonic()))
    time.sleep(0.05)
    probing[0] = False
    out = {name: marks[i + 1][1] - t for i, (name, t) in enumerate(marks[:-1])}
    out["total"] = marks[-1][1] - marks[0][1]
    out["longest_wait_for_the_interpreter"] = longest[0]
    out["subscribers_matched"] = float(matched)
    for s in subs:
        if mode == "stop":
            s.send_signal(signal.SIGCONT)
            s.kill()
        try:
            s.wait(5)
        except subprocess.TimeoutExpired:
            s.kill()
    return out


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--mode", choices=MODES, default="kill",
                    help="what happens to the subscribers before the clean-up")
    ap.add_argument("--extra", type=int, default=30, help="more latched publishers")
    ap.add_argument("--subscriber", action="store_true", help=argparse.SUPPRESS)
    args = ap.parse_args()
    if args.subscriber:
        _subscriber()
        return
    res = _publisher(args.mode, args.extra)
    print(f"mode {args.mode}: " + ", ".join(f"{k} {v:.3f}" for k, v in res.items()), flush=True)
    os._exit(0)


if __name__ == "__main__":
    main()
