"""Where a sweep's chunks run: loky processes on this machine, or a Dask cluster.

Locally, ``workers x Numba threads = cores`` (``os.cpu_count()`` as joblib counts it,
honouring CPU affinity and cgroup quotas, or the number asked for): as many worker
processes as there are chunks, up to the core count, the spare cores going to Numba
threads. On Dask each chunk runs on one Numba thread and the cluster's worker threads
provide the parallelism. Locally chunks run through joblib's loky backend, on Dask as
futures of the cluster's client; either way results come back in completion order.

Faults: a loky worker polls its parent and exits when the parent has died (a ``kill
-9`` of the sweep leaves no orphan computing for nobody), and leaves Ctrl-C to the
parent. On Dask, a chunk whose
worker dies is rerun on another worker, as the scheduler does; if the cluster has no
worker at all for DASK_NO_WORKERS_GRACE_S, the sweep stops with ``WorkersLost``
instead of waiting forever.
"""

import itertools
import os
import signal
import threading
import time
import warnings
from contextlib import contextmanager
from dataclasses import dataclass

import joblib
import numba
import numpy as np
from joblib import Parallel, delayed, parallel_config

from kernels.models import variant

from ..model.rollout import PackedBatch, resolve_integrator
from .simulation import run_packed

BACKENDS = ("loky", "dask")

WINDOW_PER_WORKER = 8
"""Tasks submitted at a time per worker: bounds the results held in memory."""

PARENT_POLL_S = 0.5
"""How often a loky worker checks that the sweep's process is still alive, s."""

DASK_NO_WORKERS_GRACE_S = 20.0
"""How long a Dask sweep waits for a worker to (re)join a cluster left with none, s.

Long enough for a nanny to restart a killed worker (a few seconds) or a scaler to add
one; short enough that a sweep whose cluster is gone ends well within a minute.
"""

DASK_POLL_S = 1.0
"""How often a Dask sweep waiting for results checks that the cluster has workers, s."""


class WorkersLost(RuntimeError):
    """The Dask cluster has had no worker for DASK_NO_WORKERS_GRACE_S: no chunk can finish."""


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
def dask_workers(scheduler, model="thesis", integrator=None):
    """Connect to a Dask scheduler (an address, or a distributed.Client) for one sweep.

    Loads the kernel of ``model`` and ``integrator`` on one worker, then on one worker
    per other host, so that no two processes sharing a Numba cache build it at once.
    """
    try:
        import distributed
    except ImportError:
        raise ValueError("the dask backend needs dask.distributed: "
                         "pip install 'rollover-sweeper[dask]'") from None
    if scheduler is None:
        raise ValueError("the dask backend needs a scheduler address, e.g. --scheduler tcp://10.0.0.5:8786")
    own_client = not isinstance(scheduler, distributed.Client)
    if own_client:
        _check_scheduler_address(scheduler)
    try:
        client = distributed.Client(scheduler, timeout=30, set_as_default=False) if own_client else scheduler
    except OSError as err:
        raise ValueError(f"cannot reach the Dask scheduler at {scheduler!r}: {err}") from None
    try:
        workers = client.scheduler_info(n_workers=-1)["workers"]
        if not workers:
            raise ValueError(f"the Dask cluster at {client.scheduler.address} has no workers")
        _warm_cluster(client, workers, model, integrator)
        n_threads = sum(info["nthreads"] for info in workers.values())
        yield Workers("dask", n_threads, 1, client, f"the Dask cluster at {client.scheduler.address}")
    finally:
        if own_client:
            client.close()


def _check_scheduler_address(scheduler):
    """ValueError naming the scheduler unless it parses as an address.

    A Client given an address it cannot parse raises, but leaves its event loop
    running: the process then hangs for a minute at exit. So the address is checked
    before any Client exists.
    """
    from distributed.comm import get_address_host_port, parse_address
    if not isinstance(scheduler, str):
        raise ValueError(f"scheduler must be an address such as tcp://10.0.0.5:8786, got {scheduler!r}")
    try:
        scheme, _ = parse_address(scheduler)
        if scheme in ("tcp", "tls", "ws", "wss"):
            get_address_host_port(scheduler)
    except ValueError as err:
        raise ValueError(f"scheduler {scheduler!r} is not a Dask scheduler address ({err}); "
                         f"e.g. tcp://10.0.0.5:8786") from None


def init_local_worker(parent_pid):
    """Loky worker initializer: leave Ctrl-C to the parent, and exit when the parent dies.

    Ctrl-C reaches every process of the terminal's process group; the parent stops the
    sweep and ends its workers, so a worker ignores SIGINT rather than print a
    traceback of its own. A worker whose parent died is re-parented, so its parent pid
    changes; it then exits at once (its chunk's result could go nowhere). That is
    checked every PARENT_POLL_S from a daemon thread; a chunk running in a Numba
    kernel holds the GIL, so the exit comes at the latest when that kernel returns.
    """
    signal.signal(signal.SIGINT, signal.SIG_IGN)

    def watch():
        while os.getppid() == parent_pid:
            time.sleep(PARENT_POLL_S)
        os._exit(1)

    threading.Thread(target=watch, name="exit-with-parent", daemon=True).start()


def warm_kernel(model="thesis", integrator=None):
    """Compile the batch kernel of ``model`` and ``integrator`` (None: the variant's
    default), or load it from Numba's disk cache, with a 2-step run.

    Run it in the parent before starting workers: several processes building the
    cache at once can race (numba issue 4807), so workers should only load it.
    """
    entry = variant(model)
    defaults = entry.defaults()
    params = np.array([[defaults[name] for name in entry.param_names]])
    times = np.array([[0.0, 0.002]])
    packed = PackedBatch(params, times, np.zeros((1, 2)), np.zeros((1, 2)),
                         np.array([2], dtype=np.int64), np.zeros(1), np.zeros(1, dtype=np.int64),
                         model=model, integrator=resolve_integrator(model, integrator))
    run_packed(packed, 0.001, 90.0, n_threads=1)


def _warm_cluster(client, workers, model, integrator):
    by_host = {}
    for address, info in workers.items():
        by_host.setdefault(info["host"], address)
    first, *others = list(by_host.values())
    try:
        client.run(warm_kernel, model, integrator, workers=[first])
        if others:
            client.run(warm_kernel, model, integrator, workers=others)
    except ModuleNotFoundError as err:
        raise ValueError(f"Dask workers cannot import {err.name!r}: install rollover-sweeper "
                         f"on every worker") from None


def map_unordered(compute, tasks, workers):
    """Yield ``compute(task)`` for each task, in completion order, on ``workers``.

    At most WINDOW_PER_WORKER tasks per worker are submitted and not yet consumed, so
    results waiting in memory never exceed one window, whatever the number of tasks.
    Raises WorkersLost if a Dask cluster is left without workers.
    """
    if workers.backend == "dask":
        yield from _dask_unordered(compute, tasks, workers)
        return
    # max_nbytes=None: chunk arrays are small; no memory-mapped temporary files
    config = parallel_config(backend="loky", inner_max_num_threads=workers.n_threads, max_nbytes=None,
                             initializer=init_local_worker, initargs=(os.getpid(),))
    n_jobs = workers.n_workers
    # joblib dispatches a new task whenever one completes, whether or not its result has
    # been consumed: hence windows
    window = WINDOW_PER_WORKER * workers.n_workers
    tasks = iter(tasks)
    batch = list(itertools.islice(tasks, window))
    if not batch:
        return
    with config, Parallel(n_jobs=n_jobs, return_as="generator_unordered", batch_size=1,
                          pre_dispatch="2*n_jobs") as runner, warnings.catch_warnings():
        # a sweep stopped early (Ctrl-C, a failed chunk) drops the chunks in flight on
        # purpose; completed ones are on disk, and the caller says so
        warnings.filterwarnings("ignore", message=r"\d+ tasks (have been successfully executed|which were "
                                r"still being processed)", category=UserWarning)
        while batch:
            yield from runner(delayed(compute)(task) for task in batch)
            batch = list(itertools.islice(tasks, window))


def _dask_unordered(compute, tasks, workers):
    """map_unordered on a Dask cluster: futures, a sliding window, a watch on the workers."""
    import distributed

    client = workers.client
    window = WINDOW_PER_WORKER * workers.n_workers
    tasks = iter(tasks)
    pending = set()
    empty_since = None
    try:
        while True:
            for task in itertools.islice(tasks, window - len(pending)):
                # pure=False: two chunks are never one task, whatever their arguments hash to
                pending.add(client.submit(compute, task, pure=False))
            if not pending:
                return
            try:
                with client.as_current():
                    done, _ = distributed.wait(list(pending), timeout=DASK_POLL_S,
                                               return_when="FIRST_COMPLETED")
            except TimeoutError:
                done = ()
            for future in done:
                pending.discard(future)
                yield future.result()
            if done:
                empty_since = None
                continue
            empty_since = _check_workers(client, empty_since)
    finally:
        if pending:
            client.cancel(list(pending))


def _check_workers(client, empty_since):
    """When the cluster was first seen without workers (None: it has some); WorkersLost after
    DASK_NO_WORKERS_GRACE_S without any."""
    if client.nthreads():
        return None
    now = time.monotonic()
    if empty_since is None:
        return now
    if now - empty_since >= DASK_NO_WORKERS_GRACE_S:
        raise WorkersLost(f"the Dask cluster at {client.scheduler.address} has had no workers for "
                          f"{now - empty_since:.0f} s")
    return empty_since
