"""Runs on a cluster through Dask: each run one task of a running ``dask.distributed`` scheduler.

``forcechains study ... --scheduler ADDRESS`` and ``forcechains simulate SCENE --seeds N --scheduler
ADDRESS`` hand each run to the cluster instead of a local process: the task starts the same ``forcechains
simulate`` (and ``analyze``) processes a local run starts, in the same run folder, so the folders and tables
are those of a local study, and a study resumes the same way. The run folders must be on a file system
every worker sees (an absolute path is sent). Without ``--scheduler`` nothing changes.

    from dask.distributed import LocalCluster
    cluster = LocalCluster(n_workers=2, threads_per_worker=1)   # or dask_jobqueue.SLURMCluster(...)
    # forcechains study inputs/punch-default.toml --scheduler cluster.scheduler_address
"""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path
from typing import Any

from analysis.errors import InputError

from .pipeline import Outcome, run_pipeline


def connect(address: str, timeout: float = 30.0) -> Any:
    """A ``dask.distributed.Client`` of the scheduler at `address` (``tcp://host:port``), waiting up to
    `timeout` seconds for it to answer.

    Raises
    ------
    InputError
        When Dask is not installed (``pip install forcechains[cluster]``) or no scheduler answers there.
    """
    try:
        from dask.distributed import Client
    except ImportError as error:
        raise InputError("--scheduler needs dask.distributed: pip install 'forcechains[cluster]'") from error
    try:
        return Client(address, timeout=timeout)
    except (OSError, TimeoutError) as error:
        raise InputError(f"--scheduler {address}: no Dask scheduler answers there ({error})") from error


def slots(client: Any) -> int:
    """The cluster's worker threads: how many runs it takes at a time."""
    return max(1, sum(client.nthreads().values()))


def task_runner(client: Any) -> Callable[..., Any]:
    """A function ``call(function, *arguments)`` that runs ``function(*arguments)`` as one task of the cluster
    and returns its result (each call its own task: ``pure=False``)."""

    def call(function: Callable[..., Any], *arguments: Any) -> Any:
        return client.submit(function, *arguments, pure=False).result()

    return call


def simulate_task(folder: Path, scene: Path | None, engine: str, ranks: int, extra: tuple[str, ...]) -> Outcome:
    """One ``forcechains simulate`` of `scene` into `folder` (or its resumption), as a task runs it; its output
    goes to ``folder``'s ``.log`` beside it (``RUN/seed-N.log``)."""
    folder.parent.mkdir(parents=True, exist_ok=True)
    with open(folder.with_suffix(".log"), "a") as log:
        return run_pipeline(folder, scene, engine=engine, ranks=ranks, simulate_extra=extra, analyse=False, log=log)


def simulate_all(client: Any, runs: list[tuple[Path, Path | None]], engine: str, ranks: int,
                 extra: tuple[str, ...]) -> dict[Path, Outcome]:
    """`simulate_task` of every (folder, scene) of `runs` at once on the cluster; each one's outcome."""
    futures = {folder: client.submit(simulate_task, folder.resolve(), None if scene is None else scene.resolve(),
                                     engine, ranks, extra, pure=False) for folder, scene in runs}
    return {folder: future.result() for folder, future in futures.items()}
