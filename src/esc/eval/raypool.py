"""``esc eval --backend ray``: the episodes of an evaluation as tasks of a Ray cluster.

Ray is the distributed engine; nothing here schedules. One actor per worker holds an episode
runner (built once: the detector, the prior model); Ray's :class:`ray.util.ActorPool` hands
out the jobs. An actor that dies mid-episode (a lost process or node) is restarted by Ray
(``max_restarts``) and its episode is run again (``max_task_retries``). Records come back to
the driver, which stores each as it arrives (:mod:`esc.eval.store`), so a run cut short
resumes from them.

``address``: ``None`` starts a local Ray with ``workers`` CPUs; ``"auto"`` joins the cluster
this machine is part of (``ray start``); ``"ray://HOST:10001"`` connects a Ray client. Every
node of a cluster needs esc-ros installed as here (``bash scripts/setup.sh``), or a Ray
``runtime_env`` that provides it.
"""

from __future__ import annotations

from collections.abc import Callable, Iterator, Sequence
from typing import Any

RESTARTS = 3  # an actor (and its episode) is retried this many times before the job fails


def ray_records(jobs: Sequence[tuple[Any, str, str]], settings: Any, graph: str, workers: int,
                address: str | None) -> Iterator[dict[str, Any]]:
    """Run ``jobs`` (episode, method, split) on Ray; yield each record as it finishes.

    :raises ImportError: Ray is not installed.
    """
    import ray
    from ray.util import ActorPool

    started_here = not ray.is_initialized()
    if started_here:
        if address is None:
            ray.init(num_cpus=workers, include_dashboard=False, log_to_driver=True,
                     configure_logging=False)
        else:
            ray.init(address=address, log_to_driver=True, configure_logging=False)
    try:
        if address is not None:
            workers = max(1, min(workers, int(ray.cluster_resources().get("CPU", 1))))
        worker_cls = ray.remote(num_cpus=1, max_restarts=RESTARTS,
                                max_task_retries=RESTARTS)(EpisodeWorker)
        actors = [worker_cls.remote(settings, graph) for _ in range(min(workers, len(jobs)))]
        pool = ActorPool(actors)
        run: Callable[[Any, Any], Any] = lambda actor, job: actor.run.remote(job)  # noqa: E731
        yield from pool.map_unordered(run, list(jobs))
    finally:
        if started_here:
            ray.shutdown()


class EpisodeWorker:
    """A Ray actor's state: one episode runner, as a pool process of ``--workers`` has."""

    def __init__(self, settings: Any, graph: str, profile: str = "small") -> None:
        from esc.eval.worker import init_worker

        init_worker(settings, graph, profile)

    def run(self, job: tuple[Any, str, str]) -> dict[str, Any]:
        """One (episode, method, split): its record, or ``{..., "error": ...}``."""
        from esc.eval.worker import run_job

        return run_job(job)

    def pid(self) -> int:
        """The worker's process id (tests kill it)."""
        import os

        return os.getpid()
