"""Run a stage's per-frame function over its tasks: in the calling process, in a bounded pool of
worker processes, or on a dask.distributed cluster. Each yields ``(task, result)`` as results arrive.

Memory stays bounded: a task is a frame index, a worker holds one frame at a time, results are small
summaries (the images go to disk inside the worker), and a pool worker is replaced after
``max_tasks_per_worker`` frames. The cluster executor keeps at most a few tasks per worker in flight.
"""
from __future__ import annotations

import multiprocessing
from typing import Any, Callable, Iterable, Iterator, Optional, Sequence, Tuple

from .errors import ProcessError

TaskFunction = Callable[[Any, Any], Any]

_worker_function: Optional[TaskFunction] = None
_worker_context: Any = None


def call_task(function: TaskFunction, context: Any, task: Any) -> Any:
    """Run one task; an OpenCV failure (a corrupt image, mismatched sizes) becomes one clear line."""
    import cv2
    try:
        return function(context, task)
    except cv2.error as err:
        reason = str(err).strip().splitlines()[-1] if str(err).strip() else repr(err)
        raise ProcessError(f"task {task!r}: OpenCV failed: {reason}") from err


def _init_worker(function: TaskFunction, context: Any) -> None:
    # The context (calibration, maps) is sent once per worker, not once per frame.
    global _worker_function, _worker_context
    import cv2
    cv2.setNumThreads(1)  # the pool is the parallelism; OpenCV's own threads would oversubscribe
    _worker_function, _worker_context = function, context


def _run_in_worker(task: Any) -> Tuple[Any, Any]:
    return task, call_task(_worker_function, _worker_context, task)


def run_serial(function: TaskFunction, context: Any, tasks: Sequence[Any]) -> Iterator[Tuple[Any, Any]]:
    for task in tasks:
        yield task, call_task(function, context, task)


def run_pool(function: TaskFunction, context: Any, tasks: Sequence[Any], workers: int,
             max_tasks_per_worker: int) -> Iterator[Tuple[Any, Any]]:
    # spawn: a fresh interpreter per worker; forking a process that already runs OpenCV's thread
    # pool can deadlock.
    ctx = multiprocessing.get_context("spawn")
    with ctx.Pool(processes=workers, initializer=_init_worker, initargs=(function, context),
                  maxtasksperchild=max_tasks_per_worker) as pool:
        yield from pool.imap_unordered(_run_in_worker, tasks, chunksize=1)


def _run_on_cluster_task(function: TaskFunction, context: Any, task: Any) -> Tuple[Any, Any]:
    return task, call_task(function, context, task)


def run_cluster(function: TaskFunction, context: Any, tasks: Sequence[Any], scheduler: Any,
                in_flight_per_worker: int = 4, connect_timeout_s: float = 10.0) -> Iterator[Tuple[Any, Any]]:
    """Run on a dask.distributed scheduler (an address such as tcp://host:8786, or a Client).

    Workers write their outputs to the clip folder, so the clip must be on storage the workers share.
    """
    try:
        import distributed
    except ImportError as err:
        raise ProcessError("--scheduler needs dask.distributed: apt-get install python3-distributed") from err
    own_client = not isinstance(scheduler, distributed.Client)
    try:
        client = (distributed.Client(scheduler, set_as_default=False, timeout=connect_timeout_s)
                  if own_client else scheduler)
    except (OSError, ValueError, TimeoutError) as err:
        raise ProcessError(f"cannot connect to the dask scheduler {scheduler}: {err}") from err
    try:
        [context_future] = client.scatter([context], broadcast=True)
        limit = max(1, len(client.scheduler_info().get("workers", {})) * in_flight_per_worker)
        pending = iter(tasks)
        running = distributed.as_completed(loop=client.loop)

        def submit_next() -> bool:
            for task in pending:
                running.add(client.submit(_run_on_cluster_task, function, context_future, task, pure=False))
                return True
            return False

        for _ in range(limit):
            if not submit_next():
                break
        for future in running:
            yield future.result()
            future.release()
            submit_next()
    finally:
        if own_client:
            client.close()


def run_tasks(function: TaskFunction, context: Any, tasks: Iterable[Any], workers: int = 1,
              max_tasks_per_worker: int = 200, scheduler: Any = None) -> Iterator[Tuple[Any, Any]]:
    tasks = list(tasks)
    if scheduler is not None:
        return run_cluster(function, context, tasks, scheduler)
    if workers <= 1 or len(tasks) <= 1:
        return run_serial(function, context, tasks)
    return run_pool(function, context, tasks, min(workers, len(tasks)), max_tasks_per_worker)
