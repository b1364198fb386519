"""One evaluation worker's state: the episode runner of this process, built once.

``esc eval`` runs its jobs here in one of three ways, all through these functions: in its own
process (``--workers 1``), in a pool of spawned processes (each runs :func:`init_worker` as its
initializer), or in Ray actors (:mod:`esc.eval.raypool`). A job is one (episode, row, split);
a worker keeps its runner (the detector and the prior model loaded, one world per house)
across jobs.
"""

from __future__ import annotations

from typing import Any

from esc.eval.inproc import EvalSettings, cache_friendly

Job = tuple[Any, str, str]  # (episode, row, split)
EpisodeJob = tuple[Any, list[str], str]  # (episode, rows, split)

_RUNNER: Any = None  # this process's runner (InprocRunner or RosGraphRunner)


def init_worker(settings: EvalSettings, graph: str, profile: str = "small") -> None:
    """Build this process's runner: ``graph`` ``inproc``, ``ros`` or ``ros-realtime``."""
    global _RUNNER
    if graph == "inproc":
        from esc.eval.inproc import InprocRunner

        _RUNNER = InprocRunner(settings)
    else:
        from esc.eval.rosgraph import RosGraphRunner

        _RUNNER = RosGraphRunner(settings, realtime=graph == "ros-realtime",
                                 house_profile=profile)


def close_worker() -> None:
    """Release this process's runner (its graph and rclpy context, its simulator)."""
    global _RUNNER
    if _RUNNER is not None:
        _RUNNER.close()
        _RUNNER = None


def run_job(job: Job) -> dict[str, Any]:
    """One (episode, row, split): its record, or ``{episode_id, method, error}`` when the
    runner raised (the run goes on with the other jobs)."""
    if _RUNNER is None:
        raise RuntimeError("run_job before init_worker")
    ep, method, split = job
    try:
        record: dict[str, Any] = _RUNNER.run(ep, method, split)
    except Exception as exc:
        return {"episode_id": ep.episode_id, "method": method, "error": f"{type(exc).__name__}:"
                f" {exc}"}
    return record


def run_episode(job: EpisodeJob) -> list[dict[str, Any]]:
    """All the pending rows of one episode, in one worker, in a cache-friendly order (the
    world's frame cache then serves the poses the rows share)."""
    ep, methods, split = job
    return [run_job((ep, m, split)) for m in cache_friendly(list(methods))]


def by_episode(jobs: list[Job]) -> list[EpisodeJob]:
    """Jobs grouped by episode, in their order."""
    groups: dict[str, EpisodeJob] = {}
    for ep, m, split in jobs:
        groups.setdefault(ep.episode_id, (ep, [], split))[1].append(m)
    return list(groups.values())
