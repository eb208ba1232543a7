"""Frame-parallel maps: serial, local processes, or a running Dask cluster.

Each frame is analysed independently, so frames are farmed out whole; the
results come back in input order, identical to a serial run.
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Callable, Sequence, TypeVar

if TYPE_CHECKING:
    from tqdm import tqdm

Item = TypeVar("Item")
Result = TypeVar("Result")


def map_frames(
    function: Callable[[Item], Result],
    items: Sequence[Item],
    workers: int = 1,
    scheduler: str | None = None,
    progress: tqdm | None = None,
) -> list[Result]:
    """``[function(item) for item in items]``, in parallel where asked, advancing a progress bar.

    Parameters
    ----------
    function : picklable callable
        Applied to each item (a module-level function, for processes and Dask).
    items : sequence
        One per frame (file paths, say): small, cheap to send.
    workers : int
        Local worker processes; 1 runs in this process.
    scheduler : str, optional
        Address of a running ``dask.distributed`` scheduler (``tcp://host:8786``);
        overrides `workers`. Needs the ``dask[distributed]`` package.
    progress : tqdm, optional
        The caller's bar, advanced by one as each item is done and left open,
        so that one bar can count the items of several calls.

    Returns
    -------
    list
        The results in the order of `items`.
    """
    if workers < 1:
        raise ValueError(f"workers must be >= 1, got {workers}")
    from concurrent.futures import ProcessPoolExecutor, as_completed  # a single snapshot's analysis does without

    done = progress.update if progress is not None else lambda: None
    results: list = [None] * len(items)
    if scheduler is not None:
        from dask.distributed import Client, as_completed as dask_completed

        with Client(scheduler) as client:
            futures = client.map(function, list(items), pure=False)
            index = {future.key: k for k, future in enumerate(futures)}
            for future in dask_completed(futures):
                results[index[future.key]] = future.result()
                done()
    elif workers == 1:
        for k, item in enumerate(items):
            results[k] = function(item)
            done()
    else:
        with ProcessPoolExecutor(max_workers=workers) as pool:
            futures = {pool.submit(function, item): k for k, item in enumerate(items)}
            for future in as_completed(futures):
                results[futures[future]] = future.result()
                done()
    return results
