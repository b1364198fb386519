"""SIGINT a spinning rclpy node again and again; count what it prints at exit (issue 31).

Each run starts a child process: one node with a timer that fires as often as the executor
can run it, so the main thread spends its time in rclpy's executor, which builds an rclpy
``Task`` for every callback. The child is sent SIGINT at a random moment, and everything it
wrote to stderr is searched for ``Traceback`` and ``Exception ignored``.

``--handler python`` is Python's own SIGINT handling (a ``KeyboardInterrupt`` raised wherever
the main thread happens to be: the behaviour before issue 31); ``--handler esc`` is the node
executables' (:func:`esc.ros.entry.started`). Usage::

    python scripts/sigint_repro.py --runs 200 --handler python
    python scripts/sigint_repro.py --runs 200 --handler esc
"""

from __future__ import annotations

import argparse
import os
import random
import signal
import subprocess
import sys
import time
from collections import Counter

CHILD = r"""
import sys
import rclpy
from rclpy.executors import ExternalShutdownException, SingleThreadedExecutor
from rclpy.node import Node


class Repro(Node):
    def __init__(self):
        super().__init__("sigint_repro")
        self.create_timer(0.0, lambda: None)
        print("ready", flush=True)


if sys.argv[1] == "esc":  # the node executables' own main (esc.ros.node.run)
    from esc.ros import entry, node
    entry._starting = True  # as esc.ros.entry.start sets it
    sys.exit(node.run(Repro, []))
rclpy.init()  # the plain Jazzy pattern with Python's own SIGINT handler
n = Repro()
ex = SingleThreadedExecutor()
ex.add_node(n)
try:
    ex.spin()
except (KeyboardInterrupt, ExternalShutdownException):
    pass
finally:
    ex.shutdown(timeout_sec=1.0)
    n.destroy_node()
    rclpy.try_shutdown()
"""


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--runs", type=int, default=100)
    ap.add_argument("--handler", choices=("python", "esc"), default="esc")
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--max-delay-s", type=float, default=0.3,
                    help="SIGINT after U(0, this) s of spinning")
    args = ap.parse_args()
    rng = random.Random(args.seed)
    kinds: Counter[str] = Counter()
    bad_runs = 0
    statuses: Counter[int] = Counter()
    example = ""
    for i in range(args.runs):
        env = dict(os.environ, ROS_DOMAIN_ID=str(150 + i % 50),
                   ROS_AUTOMATIC_DISCOVERY_RANGE="LOCALHOST")
        proc = subprocess.Popen([sys.executable, "-c", CHILD, args.handler], env=env,
                                stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
        assert proc.stdout is not None
        if proc.stdout.readline().strip() != "ready":
            _, err = proc.communicate()
            print(f"run {i}: the child did not start:\n{err}", file=sys.stderr)
            return 2
        time.sleep(rng.uniform(0.0, args.max_delay_s))
        proc.send_signal(signal.SIGINT)
        try:
            _, err = proc.communicate(timeout=20)
        except subprocess.TimeoutExpired:
            proc.kill()
            _, err = proc.communicate()
            kinds["hang"] += 1
        statuses[proc.returncode] += 1
        found = [line.strip() for line in err.splitlines()
                 if line.startswith(("Traceback", "Exception ignored"))
                 or "Error:" in line]
        if found:
            bad_runs += 1
            example = example or err
            for line in found:
                kinds[line[:120]] += 1
    print(f"handler {args.handler}: {args.runs} runs, {bad_runs} with a traceback or an "
          f"ignored exception at exit; exit statuses {dict(statuses)}")
    for line, n in kinds.most_common():
        print(f"  {n:>4}  {line}")
    if example:
        print("first example:\n" + example)
    return 0


if __name__ == "__main__":
    sys.exit(main())
