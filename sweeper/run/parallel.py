"""Where a sweep's chunks run: loky processes on this machine, or a Dask cluster.

Locally, ``workers x Numba threads = cores`` (``os.cpu_count()`` as joblib counts it,
honouring CPU affinity and cgroup quotas, or the number asked for): as many worker
processes as there are chunks, up to the core count, the spare cores going to Numba
threads. On Dask each chunk runs on one Numba thread and the cluster's worker threads
provide the parallelism. Either way chunks run through joblib (``parallel_config``)
and their results come back in completion order.
"""

import itertools
from contextlib import contextmanager
from dataclasses import dataclass

import joblib
import numba
import numpy as np
from joblib import Parallel, delayed, parallel_config

from ..model.rollout import PackedBatch
from ..model.thesis_vehicle import thesis_defaults
from ..model.vehicle import PARAM_NAMES
from .simulation import run_packed

BACKENDS = ("loky", "dask")

WINDOW_PER_WORKER = 8
"""Tasks submitted at a time per worker: bounds the results held in memory."""


@dataclass(frozen=True)
class Workers:
    """How chunks are spread: backend, worker count, Numba threads per chunk."""

    backend: str
    n_workers: int
    n_threads: int
    client: object = None
    where: str = "this machine"

    def describe(self):
        return (f"{_count(self.n_workers, self.backend + ' worker')} x "
                f"{_count(self.n_threads, 'Numba thread')} on {self.where}")


def _count(n, noun):
    return f"{n} {noun}{'' if n == 1 else 's'}"


def available_cores():
    """Cores this process may use (affinity and cgroup quotas included)."""
    return joblib.cpu_count()


def local_workers(n_jobs, n_chunks):
    """Workers for ``n_chunks`` chunks on ``n_jobs`` cores (None: every available core)."""
    if n_jobs is not None and (isinstance(n_jobs, bool) or not isinstance(n_jobs, int) or n_jobs < 1):
        raise ValueError(f"jobs must be an integer >= 1, got {n_jobs!r}")
    cores = n_jobs or available_cores()
    n_workers = max(1, min(cores, n_chunks))
    n_threads = max(1, cores // n_workers)
    if n_workers == 1:
        # one worker runs in this process, whose Numba pool cannot grow past its size
        n_threads = min(n_threads, numba.config.NUMBA_NUM_THREADS)
    return Workers("loky", n_workers, n_threads)


@contextmanager
def dask_workers(scheduler):
    """Connect to a Dask scheduler (an address, or a distributed.Client) for one sweep.

    Loads the kernel on one worker, then on one worker per other host, so that no two
    processes sharing a Numba cache build it at once.
    """
    try:
        import distributed
    except ImportError:
        raise ValueError("the dask backend needs dask.distributed: "
                         "pip install 'rollover-sweeper[dask]'") from None
    if scheduler is None:
        raise ValueError("the dask backend needs a scheduler address, e.g. --scheduler tcp://10.0.0.5:8786")
    own_client = not isinstance(scheduler, distributed.Client)
    try:
        client = distributed.Client(scheduler, timeout=30, set_as_default=False) if own_client else scheduler
    except OSError as err:
        raise ValueError(f"cannot reach the Dask scheduler at {scheduler!r}: {err}") from None
    try:
        workers = client.scheduler_info(n_workers=-1)["workers"]
        if not workers:
            raise ValueError(f"the Dask cluster at {client.scheduler.address} has no workers")
        _warm_cluster(client, workers)
        n_threads = sum(info["nthreads"] for info in workers.values())
        yield Workers("dask", n_threads, 1, client, f"the Dask cluster at {client.scheduler.address}")
    finally:
        if own_client:
            client.close()


def warm_kernel():
    """Compile the batch kernel, or load it from Numba's disk cache, with a 2-step run.

    Run it in the parent before starting workers: several processes building the
    cache at once can race (numba issue 4807), so workers should only load it.
    """
    defaults = thesis_defaults()
    params = np.array([[defaults[name] for name in PARAM_NAMES]])
    times = np.array([[0.0, 0.002]])
    packed = PackedBatch(params, times, np.zeros((1, 2)), np.zeros((1, 2)),
                         np.array([2], dtype=np.int64), np.zeros(1), np.zeros(1, dtype=np.int64))
    run_packed(packed, 0.001, 90.0, n_threads=1)


def _warm_cluster(client, workers):
    by_host = {}
    for address, info in workers.items():
        by_host.setdefault(info["host"], address)
    first, *others = list(by_host.values())
    try:
        client.run(warm_kernel, workers=[first])
        if others:
            client.run(warm_kernel, workers=others)
    except ModuleNotFoundError as err:
        raise ValueError(f"Dask workers cannot import {err.name!r}: install rollover-sweeper "
                         f"on every worker") from None


def map_unordered(compute, tasks, workers):
    """Yield ``compute(task)`` for each task, in completion order, on ``workers``.

    joblib dispatches a new task whenever one completes, whether or not its result has
    been consumed, so tasks are submitted in windows of WINDOW_PER_WORKER per worker:
    results waiting in memory never exceed one window, whatever the number of tasks.
    """
    if workers.backend == "dask":
        config = parallel_config(backend="dask", client=workers.client)
        n_jobs = -1
    else:
        # max_nbytes=None: chunk arrays are small; no memory-mapped temporary files
        config = parallel_config(backend="loky", inner_max_num_threads=workers.n_threads, max_nbytes=None)
        n_jobs = workers.n_workers
    window = WINDOW_PER_WORKER * workers.n_workers
    tasks = iter(tasks)
    batch = list(itertools.islice(tasks, window))
    if not batch:
        return
    with config, Parallel(n_jobs=n_jobs, return_as="generator_unordered", batch_size=1,
                          pre_dispatch="2*n_jobs") as runner:
        while batch:
            yield from runner(delayed(compute)(task) for task in batch)
            batch = list(itertools.islice(tasks, window))
