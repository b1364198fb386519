"""Malformed messages for any ROS message type, for ``esc bench fuzz``.

:func:`malformed` fills a message of any generated type by introspection, field by field, from
pools of hostile values: NaN and ±inf (and 1e308) in float fields, extreme integers, empty and
100k-character strings, Unicode junk, control characters and absolute frame ids in strings,
stamps at zero and far in the past or future, empty arrays and arrays whose length disagrees
with every other field. :func:`targeted` adds the cases a generic filler does not reach: images
whose size disagrees with their data, 0-size and 64k-wide images, wrong and unknown encodings,
maps whose info disagrees with their data, priors outside [0, 1], unknown goal names. Seeded:
the same seed gives the same messages.
"""

from __future__ import annotations

import math
import random
import time
from typing import Any

FLOATS = (math.nan, math.inf, -math.inf, 1e308, -1e308, -0.0, 0.0, 1e-320, 5e9, -1.0)
STRINGS = ("", "x" * 100_000, "\u202e\u0000\ufffd\U0001f6bd🚽", "/map", "base link",
           "\x1b[31m\n\t", "toilet\x00", "123", " ", "zebra-unicorn",
           "../../../../etc/passwd", "é" * 300)
ENCODINGS = ("rgb8", "32FC1", "16UC1", "bgr8", "mono8", "32SC1", "yuv422", "", "rgb16",
             "nonsense", "64FC1")
ARRAY_LENGTHS = (0, 1, 2, 7, 1000)
INT_RANGES = {"int8": (-128, 127), "uint8": (0, 255), "byte": (0, 255), "char": (0, 255),
              "int16": (-2**15, 2**15 - 1), "uint16": (0, 2**16 - 1),
              "int32": (-2**31, 2**31 - 1), "uint32": (0, 2**32 - 1),
              "int64": (-2**63, 2**63 - 1), "uint64": (0, 2**64 - 1)}
MAX_DEPTH = 6  # nesting levels filled (deeper fields keep their defaults)


def _int(rng: random.Random, kind: str) -> int:
    lo, hi = INT_RANGES[kind]
    return rng.choice((lo, hi, 0, 1, -1 if lo < 0 else 0, rng.randint(lo, hi)))


def _scalar(rng: random.Random, kind: str) -> Any:
    if kind in ("float", "double"):
        return rng.choice(FLOATS)
    if kind == "boolean":
        return rng.random() < 0.5
    if kind in INT_RANGES:
        return _int(rng, kind)
    if kind.startswith(("string", "wstring")):
        return rng.choice(STRINGS)
    raise KeyError(kind)


def _fill(msg: Any, rng: random.Random, depth: int) -> None:
    import importlib

    for name, kind in msg.get_fields_and_field_types().items():
        try:
            setattr(msg, name, _value(kind, getattr(msg, name), rng, depth, importlib))
        except (AssertionError, TypeError, ValueError, OverflowError, KeyError):
            continue  # rclpy refuses it at assignment: nothing a subscriber can receive


def _value(kind: str, current: Any, rng: random.Random, depth: int, importlib: Any) -> Any:
    base, _, rest = kind.partition("[")
    is_seq = kind.startswith("sequence<") or bool(rest)
    if kind.startswith("sequence<"):
        base = kind[len("sequence<"):].split(",")[0].rstrip(">")
    if is_seq:
        fixed = rest.rstrip("]") if rest and not rest.startswith("]") else ""
        n = int(fixed) if fixed.isdigit() else rng.choice(ARRAY_LENGTHS)
        if base in ("uint8", "byte", "octet", "char") and not fixed:
            return bytes(rng.getrandbits(8) for _ in range(n))
        if base in ("float", "double", "boolean") or base in INT_RANGES or \
                base.startswith("string"):
            return [_scalar(rng, base) for _ in range(n)]
        if depth >= MAX_DEPTH:
            return current
        cls = _class(base, importlib)
        out = []
        for _ in range(min(n, 20)):
            m = cls()
            _fill(m, rng, depth + 1)
            out.append(m)
        return out
    if base in ("float", "double", "boolean") or base in INT_RANGES or \
            base.startswith(("string", "wstring")):
        return _scalar(rng, base)
    if depth >= MAX_DEPTH:
        return current
    _fill(current, rng, depth + 1)
    return current


def _class(type_name: str, importlib: Any) -> Any:
    pkg, name = type_name.split("/")[0], type_name.split("/")[-1]
    return getattr(importlib.import_module(f"{pkg}.msg"), name)


def malformed(cls: Any, rng: random.Random) -> Any:
    """A message of ``cls`` with every field it accepts set to a hostile value."""
    msg = cls()
    _fill(msg, rng, 0)
    return msg


def targeted(type_name: str, rng: random.Random) -> Any | None:
    """A malformed message aimed at what the graph checks for ``type_name``, or None."""
    from esc.ros.msgtypes import message_class

    cls = message_class(type_name)
    if type_name == "sensor_msgs/msg/Image":
        m = cls()
        m.encoding = rng.choice(ENCODINGS)
        w, h = rng.choice(((0, 0), (65536, 1), (64, 48), (1, 65536), (3, 2)))
        m.width, m.height = w, h
        m.step = rng.choice((0, w, w * 3, w * 4 + 1, 2**32 - 1))
        m.data = bytes(rng.choice((0, 1, 7, w * h * 3 % 300_000, 196_608)))
        m.is_bigendian = rng.choice((0, 1, 255))
        m.header.frame_id = rng.choice(STRINGS[:6])
        return m
    if type_name == "nav_msgs/msg/OccupancyGrid":
        m = cls()
        m.info.width, m.info.height = rng.choice(((10, 10), (0, 5), (2**31, 2), (400, 400)))
        m.info.resolution = rng.choice((0.05, 0.0, -1.0, math.nan, 1e30))
        m.data = [rng.choice((-1, 0, 100, 127, -128)) for _ in range(rng.choice((0, 7, 100)))]
        return m
    if type_name == "esc_interfaces/msg/PriorTable":
        m = cls()
        m.goal = rng.choice(("toilet", "", "zebra", STRINGS[2]))
        m.kind = rng.choice(("object", "room", "", "nonsense"))
        n = rng.choice((0, 2, 5))
        m.labels = [rng.choice(("bathroom", "", "x" * 1000)) for _ in range(n)]
        m.scores = [rng.choice((-1.0, 2.0, math.nan, 1e30, 0.5))
                    for _ in range(rng.choice((0, n, n + 1)))]
        return m
    if type_name == "std_msgs/msg/String":
        return cls(data=rng.choice(("zebra", "", "123", "\x00", "🚽" * 50, "a" * 5000,
                                    "toilet\nsink", "  ")))
    if type_name == "sensor_msgs/msg/CameraInfo":
        m = cls()
        m.width, m.height = rng.choice(((0, 0), (640, 480), (2**32 - 1, 1)))
        m.k = [rng.choice(FLOATS) for _ in range(9)]
        return m
    return None


# Every topic some node of the graph subscribes to.
FUZZED = ("/camera/color/image_raw", "/camera/depth/image_raw", "/camera/camera_info", "/odom",
          "/clock", "/cmd_vel", "/esc/action", "/esc/goal", "/esc/detections/objects",
          "/esc/detections/rooms", "/esc/map", "/esc/semantic_map", "/esc/prior",
          "/esc/frontiers", "/esc/frontier", "/sim/semantic/instances",
          "/sim/semantic/instance_table", "/tf", "/tf_static")


def send_fuzz(domain_id: int, n_messages: int, seed: int, goal: str,
          log: Any) -> dict[str, Any]:
    """Send ``n_messages`` malformed messages round-robin over the fuzzed topics (and the odd
    malformed service request and action goal), then latch ``goal`` again: what the nodes
    said on /esc/status meanwhile, with the times of the fuzz and of good data's return."""
    import rclpy
    from rclpy.action import ActionClient
    from rclpy.context import Context
    from rclpy.executors import SingleThreadedExecutor
    from rclpy.node import Node
    from rclpy.signals import SignalHandlerOptions
    from std_msgs.msg import String

    from esc.ros.msgtypes import message_class
    from esc.ros.qos import pub_qos, sub_qos
    from esc.topics import topic, type_installed
    from esc_interfaces.action import FindObject
    from esc_interfaces.msg import Status
    from esc_interfaces.srv import ResetEpisode

    ctx = Context()
    rclpy.init(context=ctx, domain_id=domain_id, signal_handler_options=SignalHandlerOptions.NO)
    node = Node("esc_fuzzer", context=ctx)
    ex = SingleThreadedExecutor(context=ctx)
    ex.add_node(node)
    status: list[tuple[float, Any]] = []
    node.create_subscription(Status, "/esc/status", lambda m: status.append((time.monotonic(),
                                                                             m)),
                             sub_qos("/esc/status"))
    rng = random.Random(seed)
    topics = [t for t in FUZZED if type_installed(topic(t).type)]
    pubs = {t: (topic(t).type, node.create_publisher(message_class(topic(t).type), t,
                                                     pub_qos(t))) for t in topics}
    reset = node.create_client(ResetEpisode, "/sim/reset_episode")
    action = ActionClient(node, FindObject, "find_object")
    sent: dict[str, int] = dict.fromkeys(topics, 0)
    t0 = time.monotonic()
    try:
        for i in range(n_messages):
            name = topics[i % len(topics)]
            type_name, pub = pubs[name]
            msg = targeted(type_name, rng) if rng.random() < 0.5 else None
            if msg is None:
                msg = malformed(message_class(type_name), rng)
            try:
                pub.publish(msg)
                sent[name] += 1
            except Exception as exc:  # rclpy refuses to serialise it: nothing goes out
                print(f"  (not sent on {name}: {type(exc).__name__})", file=log)
            if i % 50 == 0:  # the odd service call and action goal, all malformed
                req = ResetEpisode.Request()
                req.split, req.episode_id = rng.choice(STRINGS), rng.choice(STRINGS)
                req.house_seed = rng.choice((-1, -(2**31), 2**31 - 1))
                req.start_x = rng.choice((float("nan"), float("inf"), 1e308))
                if reset.service_is_ready():
                    reset.call_async(req)
                if action.server_is_ready():
                    action.send_goal_async(FindObject.Goal(object_name=rng.choice(
                        ("", "123", "\x00", "🚽" * 40, "a" * 3000))))
            ex.spin_once(timeout_sec=0.0)
        fuzz_s = time.monotonic() - t0
        for _, pub in pubs.values():  # good data returns: no more junk, no latched junk
            node.destroy_publisher(pub)
        good = node.create_publisher(String, "/esc/goal", pub_qos("/esc/goal"))
        good.publish(String(data=goal))
        t_good = time.monotonic()
        end = t_good + 3.0
        while time.monotonic() < end:
            ex.spin_once(timeout_sec=0.05)
        return {"status": status, "t0": t0, "t_good": t_good, "fuzz_s": fuzz_s,
                "sent": sent, "node": node, "ex": ex, "ctx": ctx, "keep": good}
    except BaseException:
        ex.shutdown()
        ctx.try_shutdown()
        raise
