"""``esc bench transport``: latency and loss of camera images between two processes.

Two processes per setting — a publisher of ``width x height`` rgb8 images at ``rate`` Hz and a
reliable subscriber — measure the delay from ``publish()`` to the subscriber's callback (one
host clock, so the stamps compare directly). Settings: FastDDS's builtin transports, and the
project's profile (``src/esc_bringup/config/fastdds_shm.xml``, one 16 MB shared-memory
segment).
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import time
from pathlib import Path
from typing import Any

import numpy as np


def _publisher(frames: int, rate: float, width: int, height: int) -> None:
    import rclpy
    from rclpy.node import Node
    from sensor_msgs.msg import Image

    from esc.ros.qos import pub_qos

    rclpy.init()
    node = Node("bench_pub")
    pub = node.create_publisher(Image, "/bench/image", pub_qos("/camera/color/image_raw"))
    deadline = time.monotonic() + 30
    while pub.get_subscription_count() == 0 and time.monotonic() < deadline:
        rclpy.spin_once(node, timeout_sec=0.05)
    time.sleep(1.0)
    msg = Image(width=width, height=height, encoding="rgb8", step=width * 3)
    msg.data = np.random.default_rng(0).integers(0, 255, width * height * 3, np.uint8).tobytes()
    t0 = time.monotonic()
    for i in range(frames):
        now = time.time_ns()
        msg.header.stamp.sec, msg.header.stamp.nanosec = divmod(now, 1_000_000_000)
        msg.header.frame_id = str(i)
        pub.publish(msg)
        while (wait := t0 + (i + 1) / rate - time.monotonic()) > 0:
            rclpy.spin_once(node, timeout_sec=wait)
    time.sleep(2.0)
    node.destroy_node()
    rclpy.try_shutdown()


def _subscriber(frames: int, timeout_s: float) -> None:
    import rclpy
    from rclpy.node import Node
    from sensor_msgs.msg import Image

    from esc.ros.qos import profile
    from esc.topics import topic

    rclpy.init()
    node = Node("bench_sub")
    lat: list[float] = []

    def on_msg(m: Image) -> None:
        lat.append((time.time_ns() - (m.header.stamp.sec * 10**9 + m.header.stamp.nanosec)) / 1e6)

    node.create_subscription(Image, "/bench/image", on_msg,
                             profile(topic("/camera/color/image_raw").publisher))
    end = time.monotonic() + timeout_s
    while len(lat) < frames and time.monotonic() < end:
        rclpy.spin_once(node, timeout_sec=0.1)
    print(json.dumps({"latencies_ms": lat}))
    node.destroy_node()
    rclpy.try_shutdown()


def run(frames: int, rate: float, width: int, height: int, domain_id: int) -> dict[str, Any]:
    """Measure both settings; return p50/p95/max latency (ms) and loss per setting."""
    src = Path(__file__).resolve().parents[2]
    profile_file = src / "esc_bringup" / "config" / "fastdds_shm.xml"
    results: dict[str, Any] = {"frames": frames, "rate_hz": rate, "size": f"{width}x{height}"}
    for name, prof in (("builtin", None), ("esc_shm", str(profile_file))):
        env = dict(os.environ, ROS_DOMAIN_ID=str(domain_id),
                   ROS_AUTOMATIC_DISCOVERY_RANGE="LOCALHOST")
        env.pop("FASTRTPS_DEFAULT_PROFILES_FILE", None)
        if prof:
            env["FASTRTPS_DEFAULT_PROFILES_FILE"] = prof
        me = [sys.executable, "-m", "esc.ros.bench_transport"]
        sub = subprocess.Popen([*me, "--role", "sub", "--frames", str(frames)], env=env,
                               stdout=subprocess.PIPE, text=True)
        pub = subprocess.Popen([*me, "--role", "pub", "--frames", str(frames), "--rate",
                                str(rate), "--width", str(width), "--height", str(height)],
                               env=env)
        out, _ = sub.communicate(timeout=frames / rate + 90)
        pub.wait(timeout=60)
        lat = np.array(json.loads(out.strip().splitlines()[-1])["latencies_ms"])
        results[name] = {
            "received": int(lat.size),
            "lost": int(frames - lat.size),
            "p50_ms": round(float(np.percentile(lat, 50)), 2) if lat.size else None,
            "p95_ms": round(float(np.percentile(lat, 95)), 2) if lat.size else None,
            "max_ms": round(float(lat.max()), 2) if lat.size else None,
        }
    return results


def main() -> None:
    """Child-process entry: one role of the measurement."""
    p = argparse.ArgumentParser()
    p.add_argument("--role", choices=("pub", "sub"), required=True)
    p.add_argument("--frames", type=int, default=100)
    p.add_argument("--rate", type=float, default=10.0)
    p.add_argument("--width", type=int, default=640)
    p.add_argument("--height", type=int, default=480)
    a = p.parse_args()
    if a.role == "pub":
        _publisher(a.frames, a.rate, a.width, a.height)
    else:
        _subscriber(a.frames, timeout_s=a.frames / a.rate + 60)


if __name__ == "__main__":
    main()
