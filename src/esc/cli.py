"""The ``esc`` command line.

Subcommands that report figures take ``--json`` and then print one JSON object as the last
line of their output. Errors a user can fix (a missing bag, a bad parameter file, an unbuilt
workspace) print one ``esc: error: ...`` line and exit with status 2.
"""

from __future__ import annotations

import argparse
import importlib
import os
import sys
from collections.abc import Sequence

from esc import __version__
from esc.registry import LazyNames

# The demo's episode: a val house with a toilet 7.5 m (geodesic) from the start.
DEMO_EPISODE = "small-val/114-6"  # the first benchmark's houses (README)


NOISE_LEVEL_NAMES = ("perfect", "paper", "harsh")  # esc.perception.sim_detector.NOISE_LEVELS


def _domain_id(text: str) -> int:
    """``--domain-id``: a ROS domain id, 0 to 232 (Fast DDS refuses a higher one)."""
    from esc.commands.preflight import MAX_DOMAIN_ID

    try:
        value = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"not a whole number: {text!r}") from None
    if not 0 <= value <= MAX_DOMAIN_ID:
        raise argparse.ArgumentTypeError(f"{value}: a ROS domain id is 0-{MAX_DOMAIN_ID}")
    return value


def _json_option(sp: argparse.ArgumentParser) -> None:
    """``--json``: the machine-readable result, as the last line of the output."""
    sp.add_argument("--json", action="store_true", help="print a JSON object last")

def _add_noise(sp: argparse.ArgumentParser) -> None:
    sp.add_argument("--noise", default="paper", choices=NOISE_LEVEL_NAMES,
                    help="the sim detector's noise level (docs/perception.md#noise-levels; "
                    "default: %(default)s)")


def _add_approach(sp: argparse.ArgumentParser) -> None:
    sp.add_argument("--approach", default="view-point", choices=("view-point", "paper-v1"),
                    help="how a detected goal is approached (planner_node's approach: "
                    "docs/planner.md#the-last-metres); paper-v1 reproduces the records "
                    "committed before the view-point approach (default: %(default)s)")


def _add_episode_runs(sp: argparse.ArgumentParser) -> None:
    """The options of a command that runs a split's episodes in worker processes."""
    sp.add_argument("--episodes", type=int, help="only the first N episodes (after --every)")
    sp.add_argument("--every", type=int, default=1, metavar="K",
                    help="only every K-th episode of the split (default: %(default)s)")
    sp.add_argument("--workers", type=int, default=2, help="parallel worker processes "
                    "(default: %(default)s)")
    sp.add_argument("--size", default="320x240", help="camera image size (default: "
                    "%(default)s)")
    sp.add_argument("--ledger", metavar="DIR", help="also keep each record, compact and "
                    "compressed, in DIR (commit it: a run continues from it on another "
                    "machine; esc paper adds a folder per run; docs/records/README.md)")


def build_parser() -> argparse.ArgumentParser:
    """The argument parser; each subcommand's ``func`` names ``module:function`` of
    :mod:`esc.commands`, imported only when that subcommand runs."""
    p = argparse.ArgumentParser(prog="esc", description="ESC zero-shot object navigation "
                                "for ROS 2 Jazzy.")
    p.add_argument("--version", action="version", version=f"esc {__version__}")
    sub = p.add_subparsers(dest="command", required=True, metavar="COMMAND")

    def graph_args(sp: argparse.ArgumentParser) -> None:
        sp.add_argument("--params", help="ROS 2 parameter file (default: esc_bringup's "
                        "params/esc.yaml)")
        sp.add_argument("--goal", help="object to find, latched on /esc/goal")
        sp.add_argument("--seed", type=int, help="house seed for the simulator")
        sp.add_argument("--duration", type=float, help="stop after this many seconds")
        sp.add_argument("--domain-id", type=_domain_id, help="ROS_DOMAIN_ID for the graph")
        sp.add_argument("--lockstep", action="store_true",
                        help="simulator steps once per planner answer (reproducible); the "
                        "default is live: the simulator steps on its own at 10 Hz")
        sp.add_argument("--episode", metavar="SPLIT/ID",
                        help="run this benchmark episode (e.g. val/1000-0 or "
                        "small-val/104-5): its house, start "
                        "and goal; ends at STOP or the step budget and prints its metrics")
        sp.add_argument("--compression", choices=("none", "zstd"), default="zstd",
                        help="MCAP chunk compression of the recording (default: %(default)s)")
        sp.add_argument("--set", action="append", default=[], metavar="NODE.PARAM=VALUE",
                        help="override one node parameter, e.g. perception_node.backend="
                        "transformers (repeatable; VALUE is read as YAML)")
        sp.add_argument("--json", action="store_true", help="print a JSON summary last")

    sp = sub.add_parser("launch", help="start the whole graph as separate node processes")
    graph_args(sp)
    sp.add_argument("--record", metavar="DIR", help="also record every graph topic to DIR")
    sp.add_argument("--nodes", default="all",
                    help="nodes to start: all, robot (every node but the simulator), or a "
                    "comma-separated list (default: %(default)s)")
    sp.add_argument("--one-process", action="store_true",
                    help="run the robot's nodes in one process (esc_bringup's graph_node: one "
                    "rclpy context, a multi-threaded executor) instead of one each; the "
                    "simulator keeps its own")
    sp.add_argument("--camera", default="sim", choices=("sim", "realsense"),
                    help="camera topics: sim (the graph's own names) or realsense "
                    "(realsense2_camera's /camera/camera/... with depth aligned to colour, "
                    "remapped for every node but the simulator; docs/live.md)")
    sp.add_argument("--respawn", action="store_true",
                    help="restart a node that dies (after 1, 2, 4 ... 30 s; launch_ros's "
                    "respawn) instead of stopping the graph")
    sp.set_defaults(func="graph:cmd_launch")

    sp = sub.add_parser("demo", help="run the graph on the simulated house, record it, and "
                        "write a picture of the run")
    graph_args(sp)
    sp.add_argument("--out", default="results/demo", help="output folder (default: %(default)s)")
    sp.add_argument("--realtime", dest="lockstep", action="store_false",
                    help="run live (the simulator steps on its own) instead of in lockstep")
    sp.add_argument("--no-until-stop", dest="until_stop", action="store_false",
                    help="keep running after the planner stops (until --duration)")
    sp.set_defaults(func="graph:cmd_demo", episode=DEMO_EPISODE, duration=1800.0,
                    lockstep=True, until_stop=True)

    bag = sub.add_parser("bag", help="record, play and inspect MCAP bags")
    bsub = bag.add_subparsers(dest="bag_command", required=True, metavar="BAG_COMMAND")
    sp = bsub.add_parser("record", help="record topics to a new MCAP bag folder")
    sp.add_argument("bag", help="bag folder to create (must not exist)")
    sp.add_argument("--topics", nargs="+", metavar="TOPIC",
                    help="topics to record (default: every graph topic)")
    sp.add_argument("--all", action="store_true", help="also record any other topic that appears")
    sp.add_argument("--compression", choices=("none", "zstd"), default="none",
                    help="MCAP chunk compression (default: %(default)s)")
    sp.add_argument("--duration", type=float, help="stop after this many seconds")
    sp.add_argument("--discovery-timeout", type=float, default=10.0, metavar="S",
                    help="fail when a named non-graph topic has no publisher after S seconds")
    sp.set_defaults(func="bag:cmd_bag_record")
    sp = bsub.add_parser("play", help="republish a bag with its timing and a /clock")
    sp.add_argument("bag", help="bag folder")
    sp.add_argument("--topics", nargs="+", metavar="TOPIC", help="topics to play (default: all)")
    sp.add_argument("--rate", type=float, default=1.0, help="time scale (default: %(default)s)")
    sp.add_argument("--loop", action="store_true", help="start again at the end")
    sp.add_argument("--no-clock", action="store_true", help="do not publish /clock")
    sp.add_argument("--delay", type=float, default=1.0, metavar="S",
                    help="wait S seconds for subscribers before the first message")
    sp.add_argument("--wait-for-subscribers", action="store_true",
                    help="start as soon as every played topic has a subscriber; --delay is "
                         "then the longest wait")
    sp.add_argument("--wait-for-all-acked", type=float, default=5.0, metavar="S",
                    help="at the end, wait up to S seconds until every reliable subscriber has "
                         "acknowledged every message (default: %(default)s)")
    sp.add_argument("--pace-by", metavar="TOPIC",
                    help="play in lockstep with the graph: a message recorded after the bag's "
                         "n-th message on TOPIC (not played: the graph's answers, e.g. "
                         "/esc/action of a lockstep run) waits until the graph has published n "
                         "of its own on TOPIC; a replay that loses no frame on a slow machine")
    sp.add_argument("--pace-timeout", type=float, default=60.0, metavar="S",
                    help="with --pace-by, the longest wait for one answer; then the rest of "
                         "the bag plays open-loop (default: %(default)s)")
    sp.set_defaults(func="bag:cmd_bag_play")
    sp = bsub.add_parser("info", help="topics, types, counts, duration and size of a bag")
    sp.add_argument("bag", help="bag folder")
    _json_option(sp)
    sp.set_defaults(func="bag:cmd_bag_info")

    sp = sub.add_parser("oracle", help="the calibrated oracle prior's table")
    osub = sp.add_subparsers(dest="oracle_cmd", required=True, metavar="COMMAND")
    sp = osub.add_parser("estimate", help="measure P(goal near X) and P(goal in R) against a "
                         "random point or room on generated houses no split uses; write the "
                         "table the oracle backend reads")
    sp.add_argument("--houses", type=int, default=600, help="houses (default: %(default)s)")
    sp.add_argument("--first-seed", type=int, help="first house seed (default: 50000)")
    sp.add_argument("--profile", default="home", choices=("home", "small"),
                    help="house generator profile (default: %(default)s)")
    sp.add_argument("--d-object", type=float, default=1.6, metavar="M",
                    help="d_o, metres: 'near' (default: %(default)s, the planner's)")
    sp.add_argument("--out", default="results/oracle/oracle-home-v1.json",
                    help="table file (default: %(default)s; the packaged one is "
                    "src/esc/reasoning/data/oracle-home-v1.json)")
    _json_option(sp)
    sp.set_defaults(func="oracle:cmd_oracle_estimate")

    sp = sub.add_parser("prior", help="score how likely a goal is near each object or in each "
                        "room, as reasoning_node does")
    sp.add_argument("--goal", required=True, help="object to find, e.g. toilet")
    sp.add_argument("--kind", choices=("object", "room"), default="object",
                    help="object- or room-level reasoning (default: %(default)s)")
    sp.add_argument("--candidates", help="comma-separated candidates (default: the prompt's)")
    sp.add_argument("--backend", default="embedding", metavar="BACKEND",
                    choices=LazyNames("esc.reasoning.backend:PRIORS"),
                    help="prior backend: %(choices)s (default: %(default)s)")
    sp.add_argument("--model", help="model folder / hub id (deberta), model name (chat), "
                    "table file (table)")
    sp.add_argument("--chat-base-url", help="chat: OpenAI-compatible base URL")
    sp.add_argument("--control-of", metavar="BACKEND",
                    choices=LazyNames("esc.reasoning.backend:PRIORS"),
                    help="constant/shuffled: the prior whose scores the control keeps "
                    "(default: embedding)")
    sp.add_argument("--device", help="torch device (default: auto)")
    sp.add_argument("--cache-dir", help="prior cache folder (default: ~/.cache/esc/priors)")
    sp.add_argument("--no-cache", action="store_true", help="neither read nor write the cache")
    _json_option(sp)
    sp.set_defaults(func="prior:cmd_prior")

    sp = sub.add_parser("eval", help="run ESC and its baselines on an episode split; write "
                        "per-episode JSON, a CSV, a markdown table, pictures and a chart")
    sp.add_argument("--split", default="val", help="episode split (default: %(default)s)")
    sp.add_argument("--methods", default="gow,esc",
                    help="comma-separated rows: esc, esc-object, esc-room, gow, "
                    "random-frontier; METHOD@PRIOR gives a row its own prior backend, e.g. "
                    "esc@uniform (no commonsense), esc@constant and esc@shuffled (the run "
                    "prior without its ranking or on the wrong labels), esc@oracle (the houses' "
                    "measured co-occurrence; inproc only) (default: %(default)s)")
    sp.add_argument("--episodes", type=int, help="only the first N episodes of the split")
    sp.add_argument("--every", type=int, default=1, metavar="K",
                    help="only every K-th episode of the split (an even sample over its "
                    "houses; applied before --episodes)")
    sp.add_argument("--offset", type=int, default=0, metavar="I",
                    help="with --every: start at the I-th episode (default: %(default)s)")
    sp.add_argument("--graph", choices=("inproc", "ros"), default="ros",
                    help="ros: the full node graph per worker (the product); inproc: the same "
                    "core in one process (faster) (default: %(default)s)")
    sp.add_argument("--realtime", action="store_true",
                    help="with --graph ros: the simulator steps at 10 Hz on its own and the "
                    "nodes keep up or drop frames, as on a robot (default: lockstep, "
                    "reproducible)")
    sp.add_argument("--workers", type=int, default=1, help="parallel worker processes "
                    "(with --backend ray: actors; a local Ray gets this many CPUs)")
    sp.add_argument("--backend", choices=("local", "ray"), default="local",
                    help="local: this machine's processes; ray: a Ray cluster "
                    "(--ray-address) or a local Ray (default: %(default)s)")
    sp.add_argument("--ray-address", metavar="ADDR",
                    help="with --backend ray: 'auto' (the cluster this machine joined with "
                    "ray start) or ray://HOST:10001; default: RAY_ADDRESS, else a local Ray")
    sp.add_argument("--size", default="320x240", help="camera image size (default: "
                    "%(default)s; the sim's own default is 640x480)")
    sp.add_argument("--ledger", metavar="DIR", help="also keep each record, compact and "
                    "compressed, in DIR (commit it: the same command continues from it on "
                    "another machine; docs/records/README.md)")
    sp.add_argument("--out", default="results/eval", help="results folder (default: "
                    "%(default)s)")
    sp.add_argument("--no-pictures", action="store_true", help="skip the per-episode pictures")
    sp.add_argument("--prior", default="embedding", metavar="BACKEND[:MODEL]",
                    help="prior backend for the esc methods, e.g. uniform or table:FILE "
                    "(default: %(default)s; inproc only)")
    sp.add_argument("--solver", default="onehot", metavar="NAME",
                    help="PSL solver of the esc methods: onehot (the paper's), admm, psl "
                    "(the pslpython engine) or a registered one (default: %(default)s)")
    sp.add_argument("--action-space", choices=("discrete", "continuous"), default="discrete",
                    help="discrete: Habitat's MOVE_FORWARD 0.25 m / TURN 30 deg / STOP, one "
                    "action per step (the benchmark's); continuous: a robot's Twist step, a "
                    "turn and a forward motion together (default: %(default)s)")
    _add_approach(sp)
    _add_noise(sp)
    _json_option(sp)
    sp.set_defaults(func="evaluate:cmd_eval")

    sp = sub.add_parser("paper", help="one of the paper's tables (2: commonsense levels, 4: "
                        "exploration and errors, 5: PSL solvers), run and written with our "
                        "numbers, CIs and the paper's beside them")
    sp.add_argument("table", choices=("table2", "table4", "table5"))
    sp.add_argument("--split", default="val", choices=("val", "test", "smoke", "small-val",
                                                        "small-test"),
                    help="episode split (default: %(default)s; test: report once, with every "
                    "constant frozen; small-*: the first benchmark's houses)")
    sp.add_argument("--rows", type=lambda t: [m for m in t.split(",") if m], metavar="ROWS",
                    help="table2: only these of its rows (comma-separated), e.g. to run the "
                    "test split's fixed subset")
    sp.add_argument("--diagnostics", action="store_true", help="table2: also the diagnostic "
                    "rows esc-object@oracle, esc-room@oracle, esc+truth-rooms and "
                    "esc+truth-rooms@oracle")
    _add_episode_runs(sp)
    _add_approach(sp)
    sp.add_argument("--out", default="results/paper", help="results folder: runs/ holds the "
                    "episode records (an interrupted run resumes), TABLE-SPLIT-NOISE.md the "
                    "table "
                    "(default: %(default)s)")
    _add_noise(sp)
    sp.add_argument("--report-only", action="store_true", help="run nothing: write the "
                    "table from the episode runs recorded so far (an interrupted run), with "
                    "--ledger those of the committed ledger too (a table on a fresh clone)")
    sp.set_defaults(func="paper:cmd_paper")

    sp = sub.add_parser("calibrate", help="fit the sim detector's `paper` noise level: ESC on "
                        "the calib houses at a grid of noise scales, the share of failures "
                        "that are detection failures against the paper's table 4")
    sp.add_argument("--split", default="calib", help="episode split, never val or test "
                    "(default: %(default)s)")
    sp.add_argument("--scales", type=float, nargs="+", default=[0.5, 1.0, 2.0, 3.0, 4.0],
                    metavar="S", help="noise scales to run (default: %(default)s)")
    sp.add_argument("--methods", type=lambda t: [m for m in t.split(",") if m],
                    default=["esc"], help="comma-separated rows; the fit uses esc "
                    "(default: esc)")
    _add_episode_runs(sp)
    sp.add_argument("--sweep-houses", type=int, nargs="+", default=[3000, 3001], metavar="SEED",
                    help="houses of the split's profile whose sweep frames give the "
                    "per-class recall (default: %(default)s)")
    sp.add_argument("--out", default="results/calibrate", help="results folder; runs/ "
                    "resumes (default: %(default)s)")
    _json_option(sp)
    sp.set_defaults(func="calibrate:cmd_calibrate")

    sp = sub.add_parser("report", help="merge the episode records of results folders into one "
                        "report (tables, CSV, pictures, chart)")
    sp.add_argument("folders", nargs="+", help="results folders of esc eval")
    sp.add_argument("--out", required=True, help="folder for the merged report")
    sp.add_argument("--no-pictures", action="store_true", help="skip the per-episode pictures")
    _json_option(sp)
    sp.set_defaults(func="evaluate:cmd_report")

    sp = sub.add_parser("compare", help="two runs of the same rows on the same episodes, side "
                        "by side: SR and SPL by the paired bootstrap, planning failures and "
                        "their causes, steps from the first detection to STOP")
    sp.add_argument("--before", required=True, metavar="DIR",
                    help="run folder: a ledger (docs/records/<run>) or esc eval's results")
    sp.add_argument("--after", required=True, metavar="DIR", help="the same, for the other run")
    sp.add_argument("--rows", required=True, type=lambda t: [m for m in t.split(",") if m],
                    metavar="ROWS", help="comma-separated rows, e.g. gow,esc,esc@shuffled")
    sp.add_argument("--view-distance", type=float, default=1.0, metavar="M",
                    help="d_s of the after-run's stop rule (default: %(default)s)")
    sp.add_argument("--out", metavar="FILE", help="also write the markdown here")
    sp.set_defaults(func="evaluate:cmd_compare")

    bench = sub.add_parser("bench", help="measure speed (figures, not tests)")
    bsub2 = bench.add_subparsers(dest="bench_command", required=True, metavar="BENCH")
    sp = bsub2.add_parser("transport", help="image latency between processes, with and without "
                          "the project's FastDDS profile")
    sp.add_argument("--frames", type=int, default=100)
    sp.add_argument("--rate", type=float, default=10.0, help="Hz (default: %(default)s)")
    sp.add_argument("--width", type=int, default=640)
    sp.add_argument("--height", type=int, default=480)
    sp.add_argument("--domain-id", type=_domain_id, default=199,
                    help="ROS domain (default: %(default)s)")
    _json_option(sp)
    sp.set_defaults(func="bench:cmd_bench_transport")
    sp = bsub2.add_parser("latency", help="the whole graph live on an episode: camera frame "
                          "to /cmd_vel latency, the planner's control rate, each node's drops")
    sp.add_argument("--episode", default=DEMO_EPISODE, metavar="SPLIT/ID",
                    help="episode to run (default: %(default)s)")
    sp.add_argument("--seconds", type=float, default=120.0,
                    help="stop after this long if the episode has not ended (default: "
                    "%(default)s)")
    sp.add_argument("--width", type=int, default=640)
    sp.add_argument("--height", type=int, default=480)
    sp.add_argument("--domain-id", type=_domain_id, default=198, help="ROS domain (default: "
                    "%(default)s)")
    sp.add_argument("--log", help="write the nodes' output here (default: a temporary file)")
    sp.add_argument("--one-process", action="store_true",
                    help="also run the robot's nodes in one process, after the separate "
                    "run, and compare the two")
    _json_option(sp)
    sp.set_defaults(func="bench:cmd_bench_latency")
    sp = bsub2.add_parser("faults", help="kill each node with SIGKILL mid-episode under esc "
                          "launch --respawn, in lockstep and realtime: does the episode "
                          "complete, how long does recovery take")
    sp.add_argument("--episode", default="smoke/901-1", metavar="SPLIT/ID",
                    help="episode to run (default: %(default)s)")
    sp.add_argument("--nodes", help="comma-separated nodes to kill, in order (default: "
                    "perception, reasoning, planner, mapping, then the simulator; 'none' for a "
                    "run without a fault)")
    sp.add_argument("--modes", default="lockstep,realtime",
                    help="lockstep, realtime or both (default: %(default)s)")
    sp.add_argument("--width", type=int, default=160)
    sp.add_argument("--height", type=int, default=120)
    sp.add_argument("--timeout", type=float, default=300.0,
                    help="seconds after which a run is stopped (default: %(default)s)")
    sp.add_argument("--domain-id", type=_domain_id, default=150, help="ROS domain of the first run "
                    "(each run takes the next; default: %(default)s)")
    sp.add_argument("--log-dir", help="write each run's output here")
    _json_option(sp)
    sp.set_defaults(func="faults:cmd_bench_faults")
    sp = bsub2.add_parser("stop", help="launch the graph and stop it at a random moment, "
                          "N times (esc launch and ros2 launch, SIGINT and SIGTERM in turn): "
                          "hangs, non-zero exits, tracebacks at exit, stop time p50/p95/max")
    sp.add_argument("--runs", type=int, default=20, help="(default: %(default)s)")
    sp.add_argument("--episode", default="smoke/901-1", metavar="SPLIT/ID",
                    help="episode the graph runs (default: %(default)s)")
    sp.add_argument("--launchers", default="esc,ros2",
                    help="esc, ros2 or both, in turn (default: %(default)s)")
    sp.add_argument("--signals", default="SIGINT,SIGTERM",
                    help="SIGINT, SIGTERM or both, in turn (default: %(default)s)")
    sp.add_argument("--min-s", type=float, default=1.0,
                    help="earliest stop, seconds after the start (default: %(default)s)")
    sp.add_argument("--max-s", type=float, default=12.0,
                    help="latest stop, seconds after the start (default: %(default)s)")
    sp.add_argument("--hang-s", type=float, default=4.5,
                    help="a stop longer than this is a hang (the launchers escalate to "
                    "SIGTERM at 5 s; default: %(default)s)")
    sp.add_argument("--dump-s", type=float, default=3.0,
                    help="native stacks (gdb) of every process still alive this long after "
                    "the signal (default: %(default)s)")
    sp.add_argument("--seed", type=int, default=0, help="seed of the stop moments "
                    "(default: %(default)s)")
    sp.add_argument("--width", type=int, default=160)
    sp.add_argument("--height", type=int, default=120)
    sp.add_argument("--domain-id", type=_domain_id, default=100, help="ROS domain of the first run "
                    "(each run takes the next of 40; default: %(default)s)")
    sp.add_argument("--out", default="results/bench/stop",
                    help="logs and native stacks of bad runs (default: %(default)s)")
    _json_option(sp)
    sp.set_defaults(func="stopbench:cmd_bench_stop")
    sp = bsub2.add_parser("fuzz", help="malformed messages on every subscribed topic of a live "
                          "graph: per node exit status, crash and cause, errors logged, "
                          "recovered; --runs N loops with a summary")
    sp.add_argument("--episode", default="smoke/901-1", metavar="SPLIT/ID",
                    help="episode the graph runs (default: %(default)s)")
    sp.add_argument("--messages", type=int, default=10_000,
                    help="malformed messages per run (default: %(default)s)")
    sp.add_argument("--seed", type=int, default=0, help="fuzzing seed of the first run; run "
                    "i takes seed + i (default: %(default)s)")
    sp.add_argument("--runs", type=int, default=1, help="runs (default: %(default)s)")
    sp.add_argument("--seeds", help="the runs' seeds instead: '0-19', '3,5,8' (overrides "
                    "--seed and --runs)")
    sp.add_argument("--steps", type=int, default=3000,
                    help="the episode's step budget (simulator and planner max_steps), so "
                    "that the graph stays up for the whole fuzz (default: %(default)s, 300 s "
                    "at 10 Hz)")
    sp.add_argument("--width", type=int, default=160)
    sp.add_argument("--height", type=int, default=120)
    sp.add_argument("--timeout", type=float, default=600.0,
                    help="seconds after which a run is stopped (default: %(default)s)")
    sp.add_argument("--domain-id", type=_domain_id, default=170, help="ROS domain of the first run "
                    "(each run takes the next of 20; default: %(default)s)")
    sp.add_argument("--log", help="write the graph's output here (a folder with one log per "
                    "seed when there are several runs)")
    sp.add_argument("--keep-dir", default="results/bench/fuzz",
                    help="where the log of a run with a crash is always kept (default: "
                    "%(default)s)")
    _json_option(sp)
    sp.set_defaults(func="fuzz:cmd_bench_fuzz")
    sp = bsub2.add_parser("soak", help="the whole graph live and recorded for minutes: "
                          "messages lost per topic, the recorder's peak memory, each node's "
                          "memory growth")
    sp.add_argument("--minutes", type=float, default=10.0, help="(default: %(default)s)")
    sp.add_argument("--goal", default="toilet", help="goal (default: %(default)s)")
    sp.add_argument("--width", type=int, default=640)
    sp.add_argument("--height", type=int, default=480)
    sp.add_argument("--rate-hz", type=float, default=10.0,
                    help="camera and simulator rate (default: %(default)s)")
    sp.add_argument("--warmup", type=float, default=60.0,
                    help="seconds before the first memory sample (default: %(default)s)")
    sp.add_argument("--bag", help="keep the recording here (default: a temporary folder)")
    sp.add_argument("--domain-id", type=_domain_id, default=180, help="ROS domain (default: "
                    "%(default)s)")
    sp.add_argument("--log", help="write the graph's output here")
    _json_option(sp)
    sp.set_defaults(func="soak:cmd_bench_soak")
    sp = bsub2.add_parser("eval", help="episode runs per hour of esc eval's in-process "
                          "runner with its exact reuse against reuse off, in the same run; "
                          "every record must be the same")
    sp.add_argument("--split", default="val", help="split (default: %(default)s)")
    sp.add_argument("--every", type=int, default=40, help="every K-th episode (default: "
                    "%(default)s)")
    sp.add_argument("--episodes", type=int, default=3, help="episodes (default: %(default)s)")
    sp.add_argument("--rows", type=lambda t: [m for m in t.split(",") if m], metavar="ROWS",
                    help="comma-separated rows (default: esc paper table2's ten)")
    _json_option(sp)
    sp.set_defaults(func="bench:cmd_bench_eval")
    sp = bsub2.add_parser("render", help="RGB + depth + semantic frames per second")
    sp.add_argument("--frames", type=int, default=50)
    sp.add_argument("--seed", type=int, default=0, help="house seed (default: %(default)s)")
    sp.add_argument("--renderer", choices=("auto", "egl", "tiny"), default="auto")
    _json_option(sp)
    sp.set_defaults(func="bench:cmd_bench_render")

    sp = bsub2.add_parser("graph", help="episodes per hour through the node graph in "
                          "lockstep (and in-process in the same run); each node's memory "
                          "after a long episode")
    sp.add_argument("--split", default="smoke", help="split (default: %(default)s)")
    sp.add_argument("--episodes", type=int, default=4, help="episodes (default: %(default)s)")
    sp.add_argument("--method", default="esc", help="method (default: %(default)s)")
    sp.add_argument("--size", default="320x240", help="camera image size (default: "
                    "%(default)s, as esc eval)")
    sp.add_argument("--long", default="smoke/900-1", metavar="SPLIT/ID",
                    help="the long episode after which memory is read (default: %(default)s, "
                    "which spends the 500-step budget)")
    _json_option(sp)
    sp.set_defaults(func="bench:cmd_bench_graph")
    sp = bsub2.add_parser("decision", help="the whole frontier decision (frontiers, path "
                          "distances, groundings, solve) on recorded decisions, against the "
                          "reference implementation: time and changed choices")
    sp.add_argument("--decisions", default="results/bench/decisions.pkl", metavar="FILE",
                    help="recorded decisions; recorded first when the file does not exist "
                         "(default: %(default)s)")
    sp.add_argument("--split", default="val", help="split to record from (default: "
                    "%(default)s)")
    sp.add_argument("--episodes", type=int, default=40,
                    help="episodes to record from (default: %(default)s)")
    sp.add_argument("--every", type=int, default=5,
                    help="take every n-th episode, to spread over the houses (default: "
                         "%(default)s)")
    sp.add_argument("--repeat", type=int, default=3,
                    help="timing runs per decision (default: %(default)s)")
    _json_option(sp)
    sp.set_defaults(func="bench:cmd_bench_decision")
    sp = bsub2.add_parser("mapping", help="map update and frontier times; free-space IoU, object "
                          "error and room accuracy of a scripted sweep with perfect detection")
    sp.add_argument("--repeat", type=int, default=30, help="timing runs (default: %(default)s)")
    sp.add_argument("--seeds", type=int, nargs="+", default=[300, 301, 302],
                    help="houses to sweep (default: %(default)s, outside val and test)")
    sp.add_argument("--width", type=int, default=320, help="sweep image width")
    sp.add_argument("--height", type=int, default=240, help="sweep image height")
    _json_option(sp)
    sp.set_defaults(func="bench:cmd_bench_mapping")

    sp = bsub2.add_parser("psl", help="every registered PSL solver (onehot, admm, psl = the "
                          "real PSL engine, ...): time per inference and agreement with brute "
                          "force")
    sp.add_argument("--sizes", type=int, nargs="+", default=[50, 200, 500],
                    help="frontier counts (default: %(default)s)")
    sp.add_argument("--objects", type=int, default=30, help="objects (default: %(default)s)")
    sp.add_argument("--rooms", type=int, default=9, help="rooms (default: %(default)s)")
    sp.add_argument("--hinge", choices=("linear", "squared"), default="linear")
    sp.add_argument("--no-psl", action="store_true", help="skip the real PSL engine (Java)")
    sp.add_argument("--solvers", nargs="+", metavar="SOLVER",
                    choices=LazyNames("esc.planner.psl:SOLVERS"),
                    help="solvers to time: %(choices)s (default: all)")
    _json_option(sp)
    sp.set_defaults(func="bench:cmd_bench_psl")

    sp = bsub2.add_parser("prior", help="prior rank quality against ProcTHOR placements, "
                          "phrasings compared, HM3D top-1 rooms, load/score/cache times")
    _json_option(sp)
    sp.set_defaults(func="prior:cmd_bench_prior")

    sp = bsub2.add_parser("perception", help="sim detector: time per frame, precision and "
                          "recall on a sweep at each noise level (perfect, paper, harsh)")
    sp.add_argument("--seeds", type=int, nargs="+", default=[300, 301],
                    help="houses to sweep (default: %(default)s, outside val and test)")
    sp.add_argument("--width", type=int, default=640, help="image width")
    sp.add_argument("--height", type=int, default=480, help="image height")
    _json_option(sp)
    sp.set_defaults(func="bench:cmd_bench_perception")

    sp = sub.add_parser("sim", help="generate a house and write a top-down picture of it")
    sp.add_argument("--seed", type=int, default=0, help="house seed (default: %(default)s)")
    sp.add_argument("--split", help="also draw this split's episode starts and goals")
    sp.add_argument("--survey", type=int, metavar="N",
                    help="instead: statistics of N houses from --seed on")
    sp.add_argument("--profile", default="home", choices=("home", "small"),
                    help="house generator profile (default: %(default)s; --split sets its "
                    "own)")
    sp.add_argument("--out", help="picture path (default: results/sim/house_SEED.png)")
    _json_option(sp)
    sp.set_defaults(func="sim:cmd_sim")

    sp = sub.add_parser("episodes", help="summarise, list or regenerate an episode split")
    sp.add_argument("--split", default="val", help="smoke, val, test, calib, or the small "
                    "profile's small-val, small-test, small-calib (default: %(default)s)")
    sp.add_argument("--list", action="store_true", help="print every episode")
    sp.add_argument("--regenerate", action="store_true", help="rebuild the split file")
    _json_option(sp)
    sp.set_defaults(func="sim:cmd_episodes")

    sp = sub.add_parser("info", help="versions, installed executables and the topic table")
    sp.add_argument("--topics", action="store_true", help="print the topic/QoS table")
    sp.add_argument("--params", action="store_true", help="print every node's parameters")
    _json_option(sp)
    sp.set_defaults(func="info:cmd_info")
    return p


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point of ``esc``."""
    from esc.ament import NotInstalledError
    from esc.bag import BagError
    from esc.commands import UserError
    from esc.params import ParamFileError

    args = build_parser().parse_args(argv)
    module, name = args.func.split(":")
    try:
        func = getattr(importlib.import_module(f"esc.commands.{module}"), name)
        return int(func(args))
    except (UserError, BagError, ParamFileError, NotInstalledError) as exc:
        print(f"esc: error: {exc}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        return 130
    except BrokenPipeError:  # output piped into `head` and the like
        os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
        return 0


if __name__ == "__main__":
    sys.exit(main())
