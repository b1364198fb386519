"""``esc bench soak``: the whole graph live for minutes, recorded; what was lost, what grew.

``esc launch --goal G --record DIR`` runs for ``--minutes`` in its own ROS domain, live (the
simulator at ``rate_hz`` 10, 640x480 RGB-D by default), every graph topic recorded with
``esc bag record``. Reported:

* per topic, the messages the graph's nodes published (their own counts, logged when they
  stop: :class:`esc.ros.guard.GuardedNode`) against the messages in the bag: ``lost``;
* the recorder's peak resident memory (``VmHWM``);
* every node's resident memory after a warm-up (``--warmup`` s) and at the end: the growth
  in percent.
"""

from __future__ import annotations

import argparse
import json
import os
import re
import signal
import subprocess
import sys
import tempfile
import threading
import time
from pathlib import Path

import yaml

from esc.commands.faults import ORDER, _pump, _Stream

PUBLISHED = re.compile(r"^\[(\w+)\] .*\]: published: (.*)$")


def _rss_mb(pid: int) -> tuple[float, float] | None:
    """(resident, peak resident) MiB of a process, from /proc."""
    try:
        text = Path(f"/proc/{pid}/status").read_text()
    except OSError:
        return None
    vals: dict[str, str] = dict(re.findall(r"^(VmRSS|VmHWM):\s+(\d+) kB", text, re.M))
    if "VmRSS" not in vals:
        return None
    return int(vals["VmRSS"]) / 1024, int(vals.get("VmHWM") or vals["VmRSS"]) / 1024


def _children(launcher: int) -> dict[str, int]:
    import psutil  # type: ignore[import-untyped]

    found: dict[str, int] = {}
    for p in psutil.Process(launcher).children(recursive=True):
        try:
            cmd = p.cmdline()
        except psutil.Error:
            continue
        for name in ORDER:
            if any(part.endswith(f"/{name}") for part in cmd):
                found[name] = int(p.pid)
        if "record" in cmd and "bag" in cmd:
            found["recorder"] = int(p.pid)
    return found


def cmd_bench_soak(args: argparse.Namespace) -> int:
    """Run the graph live and recorded for ``--minutes``; print lost messages and memory."""
    from esc.bag import bag_info
    from esc.commands import UserError
    from esc.launch import default_params_file

    if args.minutes <= 0:
        raise UserError("--minutes must be positive")
    from esc.commands.preflight import need_graph, need_psutil

    need_graph()
    need_psutil("esc bench soak")
    seconds = args.minutes * 60.0
    params = yaml.safe_load(default_params_file().read_text())
    sim = params["sim_bridge_node"]["ros__parameters"]
    sim.update(image_width=args.width, image_height=args.height, rate_hz=args.rate_hz)
    with tempfile.TemporaryDirectory(prefix="esc-bench-soak-") as tmp:
        pfile = Path(tmp) / "params.yaml"
        pfile.write_text(yaml.safe_dump(params))
        bag = Path(args.bag) if args.bag else Path(tmp) / "soak"
        cmd = [sys.executable, "-m", "esc.cli", "launch", "--goal", args.goal, "--params",
               str(pfile), "--domain-id", str(args.domain_id), "--duration", str(seconds),
               "--record", str(bag), "--compression", "none"]
        env = dict(os.environ, PYTHONUNBUFFERED="1", ROS_DOMAIN_ID=str(args.domain_id),
                   ROS_AUTOMATIC_DISCOVERY_RANGE="LOCALHOST")
        print(f"soak: the graph live at {args.width}x{args.height}, camera {args.rate_hz:g} Hz, "
              f"recorded, for {args.minutes:g} min ...", flush=True)
        proc = subprocess.Popen(cmd, env=env, text=True, stdout=subprocess.PIPE,
                                stderr=subprocess.STDOUT, start_new_session=True)
        stream = _Stream()
        threading.Thread(target=_pump, args=(proc, stream), daemon=True).start()
        t0 = time.monotonic()
        first: dict[str, float] = {}
        last: dict[str, float] = {}
        peak_rec = 0.0
        pids: dict[str, int] = {}
        try:
            while proc.poll() is None:
                time.sleep(5.0)
                pids = _children(proc.pid) or pids
                for name, pid in pids.items():
                    mem = _rss_mb(pid)
                    if mem is None:
                        continue
                    if name == "recorder":
                        peak_rec = max(peak_rec, mem[1])
                    elapsed = time.monotonic() - t0
                    if elapsed >= args.warmup and name not in first:
                        first[name] = mem[0]
                    last[name] = mem[0]
                done = int(time.monotonic() - t0)
                if done % 60 < 5:
                    print(f"  {done // 60} min: rss " + ", ".join(
                        f"{n} {v:.0f} MiB" for n, v in sorted(last.items())), flush=True)
        except KeyboardInterrupt:
            os.killpg(proc.pid, signal.SIGINT)
            proc.wait(timeout=60)
        with stream.lock:
            text = [line for _, line in stream.lines]
        if args.log:
            Path(args.log).write_text("\n".join(text) + "\n")
        published: dict[str, int] = {}
        for line in text:
            m = PUBLISHED.match(line)
            if m:
                for item in m.group(2).split(", "):
                    name, _, n = item.rpartition("=")
                    published[name] = published.get(name, 0) + int(n)
        try:
            in_bag = {t.name: t.count for t in bag_info(bag).topics}
        except Exception as exc:  # a bag that was not closed: say so, report what we have
            raise UserError(f"the soak bag could not be read: {exc}") from None
    # Graph topics the nodes publish (the goal also comes from the launcher: not counted
    # here; rclpy's /parameter_events and /rosout are not graph topics and not recorded).
    lost = {t: published[t] - in_bag.get(t, 0) for t in sorted(published)
            if published[t] and t not in ("/parameter_events", "/rosout")}
    growth = {n: round(100.0 * (last[n] - first[n]) / first[n], 1)
              for n in sorted(first) if n in last and first[n] > 0}
    print(f"{'topic':<32} {'published':>9} {'in bag':>8} {'lost':>6}")
    for t in lost:
        print(f"{t:<32} {published[t]:>9} {in_bag.get(t, 0):>8} {lost[t]:>6}")
    print(f"recorder peak memory: {peak_rec:.0f} MiB")
    print("rss after warm-up -> end (growth): " + ", ".join(
        f"{n} {first[n]:.0f} -> {last[n]:.0f} MiB ({growth[n]:+.1f}%)" for n in growth))
    if args.json:
        print(json.dumps({"lost": lost, "published": published, "in_bag": in_bag,
                          "recorder_peak_mb": round(peak_rec, 1), "rss_growth_pct": growth,
                          "minutes": args.minutes}))
    return 0
