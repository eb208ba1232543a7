"""Frame-parallel maps: serial, local processes, or a running Dask cluster.

Each frame is analysed independently, so frames are farmed out whole; the
results come back in input order, identical to a serial run.
"""

from __future__ import annotations

from typing import Callable, Sequence, TypeVar

Item = TypeVar("Item")
Result = TypeVar("Result")


def map_frames(
    function: Callable[[Item], Result],
    items: Sequence[Item],
    workers: int = 1,
    scheduler: str | None = None,
    description: str = "frames",
) -> list[Result]:
    """``[function(item) for item in items]`` with a progress bar, in parallel where asked.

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

    Returns
    -------
    list
        The results in the order of `items`.
    """
    if workers < 1:
        raise ValueError(f"workers must be >= 1, got {workers}")
    from concurrent.futures import ProcessPoolExecutor, as_completed  # a single snapshot's analysis needs neither

    from tqdm import tqdm
    progress = tqdm(total=len(items), desc=description, unit="frame")
    results: list = [None] * len(items)
    if scheduler is not None:
        from dask.distributed import Client, as_completed as dask_completed

        with Client(scheduler) as client:
            futures = client.map(function, list(items), pure=False)
            index = {future.key: k for k, future in enumerate(futures)}
            for future in dask_completed(futures):
                results[index[future.key]] = future.result()
                progress.update()
    elif workers == 1:
        for k, item in enumerate(items):
            results[k] = function(item)
            progress.update()
    else:
        with ProcessPoolExecutor(max_workers=workers) as pool:
            futures = {pool.submit(function, item): k for k, item in enumerate(items)}
            for future in as_completed(futures):
                results[futures[future]] = future.result()
                progress.update()
    progress.close()
    return results
