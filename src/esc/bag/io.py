"""Write, read and summarise rosbag2-layout MCAP bags."""

from __future__ import annotations

import os
from collections.abc import Iterable, Iterator
from dataclasses import dataclass, field
from pathlib import Path

import yaml
from mcap.reader import make_reader
from rosbags.interfaces import (
    Qos,
    QosDurability,
    QosHistory,
    QosLiveliness,
    QosReliability,
    QosTime,
)
from rosbags.rosbag2 import (
    CompressionFormat,
    CompressionMode,
    Reader,
    ReaderError,
    StoragePlugin,
    Writer,
    WriterError,
)
from rosbags.typesys.store import Typestore

from esc.bag.errors import BagError
from esc.bag.types import ensure_type, recorded_typestore, typestore
from esc.topics import Durability, QosSpec, Reliability

COMPRESSIONS = ("none", "zstd")
_INFINITE = QosTime(sec=2147483647, nsec=4294967295)
_ZERO = QosTime(0, 0)


def to_bag_qos(spec: QosSpec) -> Qos:
    """The rosbag2 form of a keep-last QoS (what ``ros2 bag play`` re-offers on replay)."""
    return Qos(
        history=QosHistory.KEEP_LAST,
        depth=spec.depth,
        reliability=(QosReliability.RELIABLE if spec.reliability is Reliability.RELIABLE
                     else QosReliability.BEST_EFFORT),
        durability=(QosDurability.TRANSIENT_LOCAL
                    if spec.durability is Durability.TRANSIENT_LOCAL else QosDurability.VOLATILE),
        deadline=_INFINITE,
        lifespan=_INFINITE,
        liveliness=QosLiveliness.AUTOMATIC,
        liveliness_lease_duration=_INFINITE,
        avoid_ros_namespace_conventions=False,
    )


def check_new_bag_dir(path: Path) -> None:
    """Refuse a bag folder that exists or whose parent cannot be written.

    :raises BagError: with the reason.
    """
    if path.exists():
        raise BagError(f"{path} exists already; not overwriting (choose a new folder)")
    parent = path.parent if str(path.parent) else Path(".")
    if not parent.exists():
        parent = next((p for p in parent.parents if p.exists()), Path("/"))
    if not os.access(parent, os.W_OK | os.X_OK):
        raise BagError(f"cannot create {path}: {parent} is not writable")


class BagWriter:
    """A rosbag2 MCAP bag open for writing; use as a context manager or call :meth:`close`.

    :param path: bag folder to create (must not exist).
    :param compression: ``none`` or ``zstd`` (MCAP chunk compression, read transparently by
        ros2 bag, Foxglove and the mcap library).
    :raises BagError: when the folder exists or cannot be created.
    """

    def __init__(self, path: str | Path, compression: str = "none") -> None:
        self.path = Path(path)
        if compression not in COMPRESSIONS:
            raise BagError(f"unknown compression {compression!r}; use one of "
                           f"{', '.join(COMPRESSIONS)}")
        check_new_bag_dir(self.path)
        self._store = typestore()
        self._writer = Writer(self.path, version=9, storage_plugin=StoragePlugin.MCAP)
        if compression == "zstd":
            self._writer.set_compression(CompressionMode.STORAGE, CompressionFormat.ZSTD)
        try:
            self._writer.open()
        except (WriterError, OSError) as exc:
            raise BagError(f"cannot create bag {self.path}: {exc}") from None
        self._connections: dict[str, object] = {}
        self.counts: dict[str, int] = {}
        self._open = True

    def add_topic(self, topic: str, msgtype: str, qos: Iterable[Qos] = ()) -> None:
        """Declare a topic before writing to it.

        :param msgtype: ``pkg/msg/Name``.
        :param qos: the QoS profiles the topic's publishers offered.
        :raises BagError: for an unknown type or a topic declared twice with another type.
        """
        if topic in self._connections:
            conn = self._connections[topic]
            if conn.msgtype != msgtype:  # type: ignore[attr-defined]
                raise BagError(f"topic {topic} already recorded as {conn.msgtype}")  # type: ignore[attr-defined]
            return
        ensure_type(self._store, msgtype)
        self._connections[topic] = self._writer.add_connection(
            topic, msgtype, typestore=self._store, offered_qos_profiles=list(qos))
        self.counts[topic] = 0

    def write(self, topic: str, timestamp_ns: int, data: bytes | memoryview) -> None:
        """Write one CDR-serialised message received at ``timestamp_ns`` (ns since epoch)."""
        self._writer.write(self._connections[topic], timestamp_ns, data)  # type: ignore[arg-type]
        self.counts[topic] += 1

    def close(self) -> None:
        """Write the MCAP summary and ``metadata.yaml``. Safe to call twice."""
        if self._open:
            self._open = False
            self._writer.close()

    def __enter__(self) -> BagWriter:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()


@dataclass(frozen=True)
class BagMessage:
    """One recorded message: topic, type, receive time (ns) and CDR bytes."""

    topic: str
    msgtype: str
    timestamp_ns: int
    data: bytes


@dataclass
class TopicInfo:
    """Per-topic summary of a bag."""

    name: str
    type: str
    count: int
    qos: list[dict[str, object]] = field(default_factory=list)


@dataclass
class BagInfo:
    """What ``esc bag info`` prints."""

    path: str
    storage: str
    compression: str
    start_ns: int
    end_ns: int
    messages: int
    size_bytes: int
    topics: list[TopicInfo]

    @property
    def duration_s(self) -> float:
        """Time from the first to the last message, seconds."""
        return max(0, self.end_ns - self.start_ns) / 1e9


def _resolve_bag_dir(path: str | Path) -> Path:
    p = Path(path)
    if not p.exists():
        raise BagError(f"no bag at {p}")
    if p.is_file():
        if p.suffix == ".mcap" and (p.parent / "metadata.yaml").is_file():
            return p.parent
        raise BagError(f"{p}: give the bag folder (with metadata.yaml), not a file")
    if not (p / "metadata.yaml").is_file():
        raise BagError(f"{p} is not a rosbag2 bag (no metadata.yaml)")
    return p


class BagReader:
    """A rosbag2 MCAP bag open for reading.

    :raises BagError: when the folder is not a bag or its files are truncated or corrupt.
    """

    def __init__(self, path: str | Path) -> None:
        self.path = _resolve_bag_dir(path)
        try:
            meta = yaml.safe_load((self.path / "metadata.yaml").read_text())
            self._meta = meta["rosbag2_bagfile_information"]
        except (yaml.YAMLError, KeyError, TypeError):
            raise BagError(f"{self.path}/metadata.yaml is not rosbag2 metadata") from None
        storage = self._meta.get("storage_identifier", "")
        if storage != "mcap":
            raise BagError(f"{self.path}: storage {storage!r} is not mcap")
        for rel in self._meta.get("relative_file_paths", []):
            f = self.path / rel
            if not f.is_file():
                raise BagError(f"{self.path}: data file {rel} is missing")
            _check_mcap_file(f)
        try:
            self._reader = Reader(self.path)
            self._reader.open()
        except (ReaderError, OSError, ValueError, KeyError) as exc:
            raise BagError(f"cannot read bag {self.path}: {exc}") from None

    @property
    def topics(self) -> dict[str, str]:
        """Topic name → message type."""
        return {c.topic: c.msgtype for c in self._reader.connections}

    def typestore(self) -> Typestore:
        """A typestore that decodes this bag's messages with the definitions it stored
        (:func:`esc.bag.types.recorded_typestore`): an older recording still reads after a
        message of ours gained a field."""
        return recorded_typestore(
            (c.msgtype, c.msgdef.data) for c in self._reader.connections
            if c.msgdef is not None and getattr(c.msgdef.format, "name", "") == "MSG")

    def offered_qos(self, topic: str) -> list[Qos]:
        """The QoS profiles recorded for ``topic``'s publishers."""
        for c in self._reader.connections:
            if c.topic == topic:
                return list(c.ext.offered_qos_profiles)  # type: ignore[union-attr]
        return []

    def messages(self, topics: Iterable[str] | None = None) -> Iterator[BagMessage]:
        """Messages in receive-time order, optionally of some topics only.

        :raises BagError: when the data is corrupt part-way.
        """
        wanted = set(topics) if topics is not None else None
        conns = [c for c in self._reader.connections if wanted is None or c.topic in wanted]
        try:
            for conn, ts, data in self._reader.messages(connections=conns):
                yield BagMessage(conn.topic, conn.msgtype, int(ts), bytes(data))
        except (ReaderError, OSError, ValueError, KeyError) as exc:
            raise BagError(f"bag {self.path} is corrupt: {exc}") from None

    def info(self) -> BagInfo:
        """Summary of the bag."""
        counts: dict[str, int] = {}
        for c in self._reader.connections:
            counts[c.topic] = counts.get(c.topic, 0) + c.msgcount
        size = sum(f.stat().st_size for f in self.path.iterdir() if f.is_file())
        topics = [
            TopicInfo(c.topic, c.msgtype, counts[c.topic],
                      [_qos_dict(q) for q in c.ext.offered_qos_profiles])  # type: ignore[union-attr]
            for c in self._reader.connections
        ]
        return BagInfo(
            path=str(self.path), storage="mcap",
            compression=self._meta.get("compression_format", "") or self._chunk_compression(),
            start_ns=int(self._reader.start_time) if self._reader.message_count else 0,
            end_ns=int(self._reader.end_time) if self._reader.message_count else 0,
            messages=int(self._reader.message_count), size_bytes=size,
            topics=sorted(topics, key=lambda t: t.name),
        )

    def _chunk_compression(self) -> str:
        """MCAP chunk compression of the data files (``zstd``, ``lz4``) or ``none``."""
        kinds: set[str] = set()
        for rel in self._meta.get("relative_file_paths", []):
            with (self.path / rel).open("rb") as f:
                summary = make_reader(f).get_summary()
            if summary is not None:
                kinds |= {c.compression for c in summary.chunk_indexes if c.compression}
        return ",".join(sorted(kinds)) or "none"

    def close(self) -> None:
        """Close the files."""
        self._reader.close()

    def __enter__(self) -> BagReader:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()


def _qos_dict(q: Qos) -> dict[str, object]:
    return {"reliability": q.reliability.name.lower(), "durability": q.durability.name.lower(),
            "depth": q.depth}


_MCAP_MAGIC = b"\x89MCAP0\r\n"


def _check_mcap_file(path: Path) -> None:
    """Refuse an MCAP file whose header or footer magic is missing (a truncated write)."""
    size = path.stat().st_size
    with path.open("rb") as f:
        head = f.read(8)
        f.seek(max(0, size - 8))
        tail = f.read(8)
    if head != _MCAP_MAGIC:
        raise BagError(f"{path} is not an MCAP file")
    if size < 16 or tail != _MCAP_MAGIC:
        raise BagError(f"{path} is truncated (no MCAP footer): was the recorder killed?")


def bag_info(path: str | Path) -> BagInfo:
    """Summary of the bag at ``path``.

    :raises BagError: when it is not a readable bag.
    """
    with BagReader(path) as r:
        return r.info()
