"""``esc bag record | play | info``."""

from __future__ import annotations

import argparse
from pathlib import Path

from esc.commands import emit_json, human_size


def cmd_bag_info(args: argparse.Namespace) -> int:
    from dataclasses import asdict

    from esc.bag import bag_info

    info = bag_info(args.bag)
    print(f"Bag:         {info.path}")
    print(f"Storage:     {info.storage} (compression: {info.compression})")
    print(f"Size:        {human_size(info.size_bytes)}")
    print(f"Duration:    {info.duration_s:.3f} s")
    print(f"Messages:    {info.messages}")
    print("Topics:")
    width = max((len(t.name) for t in info.topics), default=0)
    for t in info.topics:
        q = t.qos[0] if t.qos else {}
        qos = f"{q.get('reliability', '?')}/{q.get('durability', '?')}" if q else "-"
        print(f"  {t.name:<{width}}  {t.count:>7}  {t.type}  [{qos}]")
    if args.json:
        obj = asdict(info)
        obj["duration_s"] = info.duration_s
        emit_json(obj)
    return 0


def cmd_bag_record(args: argparse.Namespace) -> int:
    from esc.ros.bag_record import record

    lost: dict[str, int] = {}
    counts = record(Path(args.bag), args.topics or None, args.all, args.compression,
                    args.discovery_timeout, args.duration, lost=lost)
    total = sum(counts.values())
    print(f"wrote {total} messages on {len(counts)} topics to {args.bag}")
    for name, n in sorted(counts.items()):
        print(f"  {name}: {n}" + (f" ({lost[name]} lost before recording)"
                                  if lost.get(name) else ""))
    if any(lost.values()):
        print(f"lost {sum(lost.values())} messages before recording (the middleware's count): "
              "the recorder did not keep up")
    return 0


def cmd_bag_play(args: argparse.Namespace) -> int:
    from esc.ros.bag_play import play

    counts = play(Path(args.bag), args.topics or None, args.rate, args.loop, not args.no_clock,
                  args.delay, args.wait_for_subscribers, args.wait_for_all_acked,
                  pace_by=args.pace_by, pace_timeout_s=args.pace_timeout)
    print(f"published {sum(counts.values())} messages on {len(counts)} topics")
    return 0
