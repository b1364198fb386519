"""The measurements behind ``esc bench decision|graph|eval``; the command prints them.

Each function runs its benchmark and returns a frozen result: the raw measurements (times
unrounded) with the figures derived from them, and ``as_json()``, the dict that
``--json`` prints (rounded, its keys as documented). ``progress``, when given, gets the lines
worth printing while a run is going (one per episode or per 20 decisions). Nothing here
asserts a speed; as in :mod:`esc.eval.benchmarks`, each path is timed against its reference in
the same run, interleaved.
"""

from __future__ import annotations

import contextlib
import statistics
import time
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass
from functools import partial
from typing import TYPE_CHECKING, Any

if TYPE_CHECKING:
    from esc.eval.decisions import DecisionCase
    from esc.eval.inproc import EvalSettings
    from esc.sim.episodes import Episode

Progress = Callable[[str], None]

DECISION_PATHS = ("reference", "current", "coarse")


def _say(progress: Progress | None) -> Progress:
    return progress if progress is not None else (lambda _: None)


@dataclass(frozen=True)
class DecisionBench:
    """Whole frontier decisions (frontiers, path distances, groundings, solve) taken again on
    recorded cases by each path of :data:`DECISION_PATHS`: ``reference`` (the first
    implementation), ``current`` (the default ``distance_stride``) and ``coarse`` (a coarser
    distance grid)."""

    cases: int  #: decisions timed
    grid_shape: tuple[int, int]  #: the first case's grid: (rows, columns) cells
    resolution_m: float  #: the first case's cell size, m
    repeat: int  #: timing runs per decision and path
    distance_stride: int  #: the current path's (MappingConfig's default)
    coarse_distance_stride: int  #: the coarse path's
    ms_median: Mapping[str, float]  #: path -> median over decisions of each one's median, ms
    changed_choices: Mapping[str, int]  #: path -> decisions choosing unlike the reference

    def ratio_to_reference(self, path: str) -> float:
        """How many times faster than the reference ``path`` is (medians)."""
        return self.ms_median["reference"] / self.ms_median[path]

    def as_json(self) -> dict[str, Any]:
        """What ``esc bench decision --json`` prints."""
        med = self.ms_median
        return {"cases": self.cases, "distance_stride": self.distance_stride,
                "reference_ms_median": round(med["reference"], 3),
                "coarse_distance_stride": self.coarse_distance_stride,
                "coarse_ms_median": round(med["coarse"], 3),
                "coarse_changed_choices": self.changed_choices["coarse"],
                "decision_ms_median": round(med["current"], 3),
                "decision_ratio_to_reference": round(med["current"] / med["reference"], 4),
                "changed_choices": self.changed_choices["current"]}


def decision_speed(cases: Sequence[DecisionCase], repeat: int,
                   progress: Progress | None = None) -> DecisionBench:
    """Decide every case ``repeat`` times with each path (the paths interleaved case by case,
    so that the machine's noise hits every path alike) and compare each path's choices with
    the reference's. ``progress`` gets a count every 20 decisions and at the end."""
    from esc.eval.decisions import decide, reference_groundings, same_choice
    from esc.mapping.config import MappingConfig
    from esc.mapping.frontiers import extract_frontiers, extract_frontiers_reference

    if not cases or repeat < 1:
        raise ValueError("decision_speed needs at least one case and one run")
    say = _say(progress)
    stride = MappingConfig().distance_stride
    coarse = 2 if stride == 1 else stride
    paths: dict[str, Any] = {
        "reference": extract_frontiers_reference,
        "current": partial(extract_frontiers, distance_stride=stride),
        "coarse": partial(extract_frontiers, distance_stride=coarse),
    }
    times: dict[str, list[float]] = {k: [] for k in paths}
    choices: dict[str, list[Any]] = {k: [] for k in paths}
    for n, case in enumerate(cases):
        for name, fn in paths.items():
            with reference_groundings() if name == "reference" else contextlib.nullcontext():
                runs = [decide(case, fn) for _ in range(repeat)]
            choices[name].append(runs[0][0])
            times[name].append(statistics.median(dt for _, dt in runs))
        if (n + 1) % 20 == 0 or n + 1 == len(cases):
            say(f"  {n + 1}/{len(cases)} decisions")
    changed = {k: sum(not same_choice(a, b)
                      for a, b in zip(choices["reference"], v, strict=True))
               for k, v in choices.items()}
    rows, cols = cases[0].grid.shape
    return DecisionBench(
        cases=len(cases), grid_shape=(int(rows), int(cols)),
        resolution_m=cases[0].resolution_m, repeat=repeat, distance_stride=stride,
        coarse_distance_stride=coarse,
        ms_median={k: 1000 * statistics.median(v) for k, v in times.items()},
        changed_choices=changed)


@dataclass(frozen=True)
class EpisodeTimes:
    """One runner's episodes, in order: the wall time (s) and simulator steps of each."""

    wall_s: tuple[float, ...]
    steps: tuple[int, ...]

    @property
    def episodes_per_hour(self) -> float:
        return 3600 * len(self.wall_s) / sum(self.wall_s)

    @property
    def steps_per_s(self) -> float:
        return sum(self.steps) / sum(self.wall_s)

    @property
    def wall_s_median(self) -> float:
        return statistics.median(self.wall_s)


@dataclass(frozen=True)
class GraphBench:
    """Episodes through the node graph in lockstep (``graph``) and in-process (``inproc``,
    the same core without the transport) in one run; each node's memory after a long
    episode through the graph."""

    split: str
    method: str
    width: int  #: camera image, pixels
    height: int
    inproc: EpisodeTimes
    graph: EpisodeTimes
    long_episode: str  #: SPLIT/ID of the long episode
    long_steps: int
    long_wall_s: float
    rss_mib: Mapping[str, float | None]  #: node -> resident memory after it, MiB (None: unread)

    def as_json(self) -> dict[str, Any]:
        """What ``esc bench graph --json`` prints."""
        res: dict[str, Any] = {"split": self.split, "episodes": len(self.graph.wall_s),
                               "method": self.method, "size": f"{self.width}x{self.height}"}
        for name, t in (("inproc", self.inproc), ("graph", self.graph)):
            res[f"{name}_episodes_per_hour"] = round(t.episodes_per_hour, 1)
            res[f"{name}_steps_per_s"] = round(t.steps_per_s, 2)
            res[f"{name}_wall_s_median"] = round(t.wall_s_median, 2)
        res["long_episode"] = {"episode": self.long_episode, "steps": self.long_steps,
                               "wall_s": self.long_wall_s}
        res["rss_mib_after_long_episode"] = dict(self.rss_mib)
        res["graph_ratio_to_inproc"] = round(res["graph_episodes_per_hour"]
                                             / res["inproc_episodes_per_hour"], 3)
        return res


def graph_speed(episodes: Sequence[Episode], split: str, method: str, long_episode: Episode,
                long_split: str, width: int, height: int,
                progress: Progress | None = None) -> GraphBench:
    """Run ``episodes`` in-process, then through the node graph in lockstep, then
    ``long_episode`` through the graph and read each node process's resident memory.
    ``progress`` gets a line per episode and the memory line."""
    import psutil  # type: ignore[import-untyped]

    from esc.eval.inproc import EvalSettings, InprocRunner
    from esc.eval.rosgraph import RosGraphRunner

    if not episodes:
        raise ValueError("graph_speed needs at least one episode")
    say = _say(progress)
    settings = EvalSettings(width=width, height=height, keep_trajectory=False)
    long_name = f"{long_split}/{long_episode.episode_id}"
    times: dict[str, EpisodeTimes] = {}
    long_rec: dict[str, Any] = {}
    rss: dict[str, float | None] = {}
    for name in ("inproc", "graph"):
        runner: InprocRunner | RosGraphRunner = (InprocRunner(settings) if name == "inproc"
                                                 else RosGraphRunner(settings))
        try:
            walls, steps = [], []
            for ep in episodes:
                rec = runner.run(ep, method, split)
                walls.append(float(rec["wall_s"]))
                steps.append(int(rec["steps"]))
                say(f"  {name:<6} {ep.episode_id:<8} {rec['steps']:3d} steps "
                    f"{rec['wall_s']:6.1f} s")
            times[name] = EpisodeTimes(tuple(walls), tuple(steps))
            if isinstance(runner, RosGraphRunner):
                long_rec = runner.run(long_episode, method, long_split)
                for c in runner.sup.children:
                    try:
                        rss[c.name] = round(psutil.Process(c.proc.pid).memory_info().rss
                                            / 2**20, 1)
                    except psutil.Error:
                        rss[c.name] = None
                say(f"  after {long_name} ({long_rec['steps']} steps, "
                    f"{long_rec['wall_s']:.0f} s), resident memory per node (MiB): " +
                    ", ".join(f"{k} {v}" for k, v in rss.items()))
        finally:
            runner.close()
    return GraphBench(split=split, method=method, width=width, height=height,
                      inproc=times["inproc"], graph=times["graph"], long_episode=long_name,
                      long_steps=long_rec["steps"], long_wall_s=long_rec["wall_s"],
                      rss_mib=rss)


EVAL_PATHS = ("reference", "fast")


@dataclass(frozen=True)
class EvalBench:
    """The in-process evaluation with its exact reuse (``fast``: frames by camera pose, the
    driving field) against the same code with reuse off (``reference``), alternating episode
    by episode; every record compared field by field, timings aside."""

    rows: tuple[str, ...]  #: the rows (methods) run on every episode, in their order
    wall_s: Mapping[str, tuple[float, ...]]  #: path -> each episode's time for all rows, s
    steps: Mapping[str, int]  #: path -> simulator steps of all its runs
    identical: int  #: runs whose records are the same on both paths
    different: int  #: runs whose records differ

    @property
    def episodes(self) -> int:
        return len(self.wall_s["fast"])

    @property
    def runs(self) -> int:
        """Episode runs per path: episodes x rows."""
        return self.episodes * len(self.rows)

    def runs_per_hour(self, path: str) -> float:
        return 3600 * self.runs / sum(self.wall_s[path])

    def ms_per_step(self, path: str) -> float:
        return 1000 * sum(self.wall_s[path]) / max(self.steps[path], 1)

    @property
    def speedup_median_episode(self) -> float:
        """The median over episodes of reference time / fast time."""
        return statistics.median(r / f for r, f in zip(self.wall_s["reference"],
                                                      self.wall_s["fast"], strict=True))

    def as_json(self) -> dict[str, Any]:
        """What ``esc bench eval --json`` prints."""
        per_hour = {k: self.runs_per_hour(k) for k in EVAL_PATHS}
        return {"episodes": self.episodes, "rows": list(self.rows), "runs": self.runs,
                "identical": self.identical, "different": self.different,
                "runs_per_hour": {k: round(v, 1) for k, v in per_hour.items()},
                "ms_per_step": {k: round(self.ms_per_step(k), 1) for k in EVAL_PATHS},
                "speedup_total": round(per_hour["fast"] / per_hour["reference"], 3),
                "speedup_median_episode": round(self.speedup_median_episode, 3)}


def eval_speed(episodes: Sequence[Episode], split: str, rows: Sequence[str],
               settings: EvalSettings | None = None,
               progress: Progress | None = None) -> EvalBench:
    """Run every row on every episode with both paths (which goes first alternates by
    episode) and compare the records. ``progress`` gets a line per episode and one per
    differing record. ``settings`` default to ``esc eval``'s."""
    from esc.eval.inproc import EvalSettings, InprocRunner
    from esc.eval.record import differing_fields

    if not episodes or not rows:
        raise ValueError("eval_speed needs at least one episode and one row")
    say = _say(progress)
    settings = settings or EvalSettings()
    runners = {"reference": InprocRunner(settings, fast=False),
               "fast": InprocRunner(settings, fast=True)}
    timing: dict[str, list[float]] = {k: [] for k in runners}
    steps = dict.fromkeys(runners, 0)
    same = differ = 0
    try:
        for n, ep in enumerate(episodes):
            order = ("reference", "fast") if n % 2 == 0 else ("fast", "reference")
            got: dict[str, list[dict[str, Any]]] = {}
            spent: dict[str, float] = {}
            for name in order:
                t0 = time.perf_counter()
                got[name] = [runners[name].run(ep, m, split) for m in rows]
                spent[name] = time.perf_counter() - t0
                timing[name].append(spent[name])
                steps[name] += sum(int(r["steps"]) for r in got[name])
            for a, b in zip(got["reference"], got["fast"], strict=True):
                bad = differing_fields(a, b)
                if not bad:
                    same += 1
                else:
                    differ += 1
                    say(f"  DIFFERENT: {ep.episode_id} {a['method']}: {', '.join(bad[:5])}")
            say(f"  {ep.episode_id}: reference {spent['reference']:.0f} s, fast "
                f"{spent['fast']:.0f} s ({spent['reference'] / spent['fast']:.2f}x)")
    finally:
        for r in runners.values():
            r.close()
    return EvalBench(rows=tuple(rows), wall_s={k: tuple(v) for k, v in timing.items()},
                     steps=steps, identical=same, different=differ)
