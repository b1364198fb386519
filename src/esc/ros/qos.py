"""rclpy QoS profiles from the topic table in :mod:`esc.topics`."""

from __future__ import annotations

from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy

from esc.topics import Durability, QosSpec, Reliability, topic


def profile(spec: QosSpec) -> QoSProfile:
    """An rclpy keep-last profile equal to ``spec``."""
    return QoSProfile(
        history=HistoryPolicy.KEEP_LAST,
        depth=spec.depth,
        reliability=(
            ReliabilityPolicy.RELIABLE
            if spec.reliability is Reliability.RELIABLE
            else ReliabilityPolicy.BEST_EFFORT
        ),
        durability=(
            DurabilityPolicy.TRANSIENT_LOCAL
            if spec.durability is Durability.TRANSIENT_LOCAL
            else DurabilityPolicy.VOLATILE
        ),
    )


def pub_qos(name: str) -> QoSProfile:
    """QoS a graph node publishes ``name`` with."""
    return profile(topic(name).publisher)


def sub_qos(name: str) -> QoSProfile:
    """QoS a graph node subscribes to ``name`` with."""
    return profile(topic(name).subscriber)
