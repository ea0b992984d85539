"""Run a sweep: a grid or a table of rollouts, in chunks, in parallel, into a table or a folder.

Python API
----------
``sweep(rollouts=..., grid=..., ...)``
    Build the spec and run it; returns the results DataFrame (written to ``out`` too
    if given).
``run_sweep(spec, out, ...)``
    Run a SweepSpec into a folder, resuming what is there; returns a SweepReport.
``sweep_table(spec, ...)``
    Run a SweepSpec in memory; returns the results DataFrame.

Results are the same, bit for bit, whatever the number of workers, the chunk size, the
backend, or the order of the input rows: each chunk is an independent kernel batch
(a rollout's summary does not depend on its neighbours, its position or the batch
size), and rollouts are numbered in the canonical order of ``sweeper.sweeps.table``.
"""

import sys
import time
from contextlib import contextmanager
from dataclasses import dataclass
from pathlib import Path

import pyarrow as pa

import kernels
from kernels.layout import LANES

from ..model.thesis_vehicle import THESIS_DT_S
from ..run.parallel import BACKENDS, WorkersLost, dask_workers, local_workers, map_unordered, warm_kernel
from ..run.progress import SweepProgress, progress_enabled
from ..run.simulation import DEFAULT_OVERTURN_ROLL_DEG
from .chunks import ChunkFailed, ChunkTask, compute_chunk
from .results import decode_part, result_schema, results_frame
from .spec import sweep_spec
from .storage import SweepFolder, load_results, metadata_json, missing_ranges, sweep_metadata
from .table import rollout_table

MAX_AUTO_CHUNK = 4096
"""Largest automatic chunk: memory per chunk stays a few MB, whatever the sweep's size."""

CHUNKS_PER_WORKER = 8
"""Automatic chunks aim at this many per worker, for load balance and a live progress bar."""

LARGE_SWEEP_ROLLOUTS = 1_000_000
"""A sweep of more rollouts says how many before it starts (``notify``), so that a grid
that multiplied out larger than meant can be stopped at once."""

_WORKER_DEATHS = ("TerminatedWorkerError", "BrokenProcessPool", "KilledWorker")


class WorkerDied(RuntimeError):
    """A worker process died; the message names the chunks it may have been computing."""


@dataclass(frozen=True)
class SweepReport:
    """What ``run_sweep`` did.

    Attributes
    ----------
    folder : Path
        The results folder.
    n_rollouts : int
        Rollouts in the sweep.
    n_computed, n_reused : int
        Rollouts computed by this run, and found complete on disk.
    damaged_parts : tuple of str
        Part files found incomplete or foreign to the spec, deleted and redone.
    elapsed_s, compute_s : float
        Wall time of the whole call, and of the chunk computations, s.
    workers : str
        How the chunks ran.
    chunk_size : int
        Rollouts per chunk.
    """

    folder: Path
    n_rollouts: int
    n_computed: int
    n_reused: int
    damaged_parts: tuple
    elapsed_s: float
    compute_s: float
    workers: str
    chunk_size: int

    @property
    def rollouts_per_s(self):
        return self.n_computed / self.compute_s if self.compute_s > 0 else float("nan")


def sweep(rollouts=None, grid=None, *, plans=(), model="thesis", terrain=None, integrator=None,
          dt_s=THESIS_DT_S,
          overturn_roll_deg=DEFAULT_OVERTURN_ROLL_DEG, exit_at="never", chunk_size=None,
          name="sweep", description="", out=None, n_jobs=None, backend="loky", scheduler=None,
          progress=None, overwrite=False):
    """Run the rollouts of a table and/or a grid; return one results row per rollout.

    Parameters
    ----------
    rollouts : pandas.DataFrame or sequence of Rollout or of dict, optional
        One rollout per row: "maneuver" (plan name or Plan), "peak_throttle",
        optionally "exit_at", and vehicle parameter columns (units in the names,
        aliases such as ``cg_height_above_axle_in`` accepted).
    grid : dict, optional
        Axis -> values; adds the Cartesian product of the axes ("maneuver" and
        "peak_throttle" required).
    plans : sequence of Plan
        Plans referred to by name.
    model : str
        Model variant (``kernels.models.VARIANTS``).
    terrain : Terrain, dict or str, optional
        The ground of every rollout (see ``sweep_spec``); None: flat.
    integrator : str, optional
        Integrator (None: the variant's default).
    dt_s : float
        Integrator step, s.
    overturn_roll_deg : float
        |roll| that counts as overturned, deg.
    exit_at : str
        Exit mode of rollouts that do not set one: "never", "liftoff", "overturn".
    chunk_size : int, optional
        Rollouts per kernel batch (None: automatic). Results do not depend on it.
    name, description : str
        Recorded in the metadata.
    out : str or Path, optional
        Also write the results to this folder (resumable, see ``run_sweep``).
    n_jobs : int, optional
        Cores to use with the loky backend (default: all).
    backend : {"loky", "dask"}
        Where chunks run.
    scheduler : str or distributed.Client, optional
        The Dask scheduler's address (backend "dask").
    progress : bool, optional
        Show a progress bar on stderr (default: when stderr is a terminal).
    overwrite : bool
        With ``out``: discard results already in the folder.

    Returns
    -------
    pandas.DataFrame
        Columns ``sweeper.result_columns(model)``, sorted by ``rollout_id`` (canonical
        order, see ``sweeper.sweeps.table``).
    """
    spec = sweep_spec(rollouts, grid, plans=plans, model=model, terrain=terrain, integrator=integrator,
                      dt_s=dt_s,
                      overturn_roll_deg=overturn_roll_deg,
                      exit_at=exit_at, chunk_size=chunk_size, name=name, description=description)
    options = dict(n_jobs=n_jobs, backend=backend, scheduler=scheduler, progress=progress)
    if out is None:
        return sweep_table(spec, **options)
    run_sweep(spec, out, overwrite=overwrite, **options)
    return load_results(out)[0]


def run_sweep(spec, out, *, n_jobs=None, backend="loky", scheduler=None, progress=None,
              overwrite=False, notify=None):
    """Run ``spec`` into the folder ``out``, computing only the rollouts not already there.

    Every rollout is checked before anything is written. A folder holding another
    spec's results is refused unless ``overwrite``. Complete chunks stay on disk if the
    run is interrupted; running again finishes the sweep with exactly the table an
    uninterrupted run writes.

    ``notify(text)`` receives a line before the run starts if the sweep has more than
    LARGE_SWEEP_ROLLOUTS rollouts (default: printed to stderr when the progress bar
    is shown).

    Returns
    -------
    SweepReport

    Raises
    ------
    ValueError
        Bad input (naming the field and value), or an unusable folder (SweepFolderError).
    ChunkFailed, WorkerDied
        A chunk raised, or a worker process died; completed chunks are kept.
    """
    started = time.perf_counter()
    table = rollout_table(spec)
    _check_backend(backend, n_jobs, scheduler)
    _announce_size(spec, table, notify, progress)
    metadata = sweep_metadata(spec, table)
    warm_kernel(table.model, table.integrator)
    with _parallelism(backend, n_jobs, scheduler, table.model, table.integrator) as workers, \
            SweepFolder(out, metadata, overwrite) as folder:
        scan = folder.scan
        size = _chunk_size(spec, table.n_rollouts, workers.n_workers * workers.n_threads)
        ranges = chunk_ranges(missing_ranges(scan.covered(), table.n_rollouts), size)
        workers = _fit(workers, n_jobs, len(ranges))
        enabled = progress_enabled(progress)
        with SweepProgress(table.n_rollouts, scan.n_done, enabled) as bar:
            if scan.n_done:
                bar.note(f"resuming {folder.path}: {scan.n_done} of {table.n_rollouts} rollouts done")
            for part in scan.damaged:
                bar.note(f"redoing {part.path.name}: {part.problem}")
            compute_started = time.perf_counter()
            _compute(table, metadata, ranges, workers,
                     lambda result: folder.write_part(result.first, result.stop, result.parquet, result.sha256),
                     bar,
                     saved=f"completed chunks are in {folder.path}; run again to resume")
            compute_s = time.perf_counter() - compute_started
    return SweepReport(Path(out), table.n_rollouts, table.n_rollouts - scan.n_done, scan.n_done,
                       tuple(p.path.name for p in scan.damaged), time.perf_counter() - started,
                       compute_s, workers.describe(), size)


def sweep_table(spec, *, n_jobs=None, backend="loky", scheduler=None, progress=None, notify=None):
    """Run ``spec`` in memory; return the results DataFrame sorted by ``rollout_id``
    (``notify`` as in ``run_sweep``)."""
    table = rollout_table(spec)
    _check_backend(backend, n_jobs, scheduler)
    _announce_size(spec, table, notify, progress)
    metadata = sweep_metadata(spec, table)
    warm_kernel(table.model, table.integrator)
    results = {}
    with _parallelism(backend, n_jobs, scheduler, table.model, table.integrator) as workers:
        size = _chunk_size(spec, table.n_rollouts, workers.n_workers * workers.n_threads)
        ranges = chunk_ranges([(0, table.n_rollouts)], size)
        workers = _fit(workers, n_jobs, len(ranges))
        with SweepProgress(table.n_rollouts, 0, progress_enabled(progress)) as bar:
            _compute(table, metadata, ranges, workers,
                     lambda result: results.__setitem__(result.first, result.parquet),
                     bar, saved="nothing was saved (no output folder)")
    ordered = [decode_part(results.pop(first)) for first in sorted(results)]
    return results_frame(pa.concat_tables(ordered) if ordered else result_schema(table.model).empty_table())


def _announce_size(spec, table, notify, progress):
    if table.n_rollouts <= LARGE_SWEEP_ROLLOUTS:
        return
    if notify is None:
        if not progress_enabled(progress):
            return
        notify = _print_to_stderr
    notify(f"sweep {spec.name!r} has {table.n_rollouts:,} rollouts; starting (Ctrl-C stops it, "
           f"running it again resumes)")


def _print_to_stderr(text):
    print(text, file=sys.stderr)


def chunk_ranges(missing, size):
    """Split ranges [first, stop) into chunks of at most ``size``, cut at multiples of ``size``."""
    chunks = []
    for first, stop in missing:
        position = first
        while position < stop:
            end = min(stop, (position // size + 1) * size)
            chunks.append((position, end))
            position = end
    return chunks


def _chunk_size(spec, n_rollouts, n_cores):
    if spec.chunk_size is not None:
        return int(spec.chunk_size)
    target = -(-n_rollouts // (CHUNKS_PER_WORKER * max(1, n_cores)))
    # whole lane blocks: a partial block computes padding lanes for nothing
    target = -(-target // LANES) * LANES
    return max(LANES, min(MAX_AUTO_CHUNK, target))


def _check_backend(backend, n_jobs, scheduler):
    if backend not in BACKENDS:
        raise ValueError(f"backend must be one of {', '.join(BACKENDS)}, got {backend!r}")
    if backend == "loky" and scheduler is not None:
        raise ValueError("a scheduler address needs the dask backend (--backend dask)")
    if backend == "dask" and n_jobs is not None:
        raise ValueError("jobs applies to the loky backend; on Dask the cluster's worker threads "
                         "set the parallelism")
    if backend == "loky":
        local_workers(n_jobs, 1)


@contextmanager
def _parallelism(backend, n_jobs, scheduler, model="thesis", integrator=None):
    """Local workers, or a Dask cluster's with the kernel of ``model`` and ``integrator`` loaded."""
    if backend == "dask":
        with dask_workers(scheduler, model, integrator) as workers:
            yield workers
    else:
        yield local_workers(n_jobs, n_chunks=2**62)


def _fit(workers, n_jobs, n_chunks):
    """Fewer local workers than chunks would idle cores: give them Numba threads instead."""
    if workers.backend != "loky":
        return workers
    return local_workers(n_jobs, max(1, n_chunks))


def _compute(table, metadata, ranges, workers, on_result, bar, saved):
    stored_metadata = metadata_json(metadata)

    def tasks():
        for first, stop in ranges:
            inputs = table.inputs(first, stop)
            yield ChunkTask(first, stop, table.packed(inputs), inputs.maneuver_code, table.plan_names,
                            table.dt_s, table.overturn_roll_deg, workers.n_threads, kernels.SOURCES_DIGEST,
                            stored_metadata)

    compute_chunks(compute_chunk, tasks(), workers, on_result, bar, saved, "rollouts")


def compute_chunks(compute, tasks, workers, on_result, bar, saved, what):
    """Run chunk tasks (each with ``first`` and ``stop``) on the workers, handing each result
    to ``on_result`` as it arrives. A failed chunk or a lost worker is raised as one
    ChunkFailed / WorkerDied line naming the unfinished chunks (of ``what``, e.g.
    "rollouts") and ``saved``, what was kept."""
    in_flight = {}

    def dispatched():
        for task in tasks:
            in_flight[task.first] = f"{task.first}..{task.stop - 1}"
            yield task

    try:
        for result in map_unordered(compute, dispatched(), workers):
            on_result(result)
            in_flight.pop(result.first, None)
            bar.advance(result.stop - result.first)
    except ChunkFailed as err:
        raise ChunkFailed(f"{err}; {saved}") from err
    except WorkersLost as err:
        chunks = ", ".join(in_flight.values()) or "none dispatched"
        raise WorkerDied(f"{err}, with the chunks of {what} {chunks} unfinished; {saved}") from err
    except Exception as err:
        if type(err).__name__ not in _WORKER_DEATHS:
            raise
        chunks = ", ".join(in_flight.values()) or "none dispatched"
        cause = str(err).strip().splitlines()[0] if str(err).strip() else type(err).__name__
        raise WorkerDied(f"a worker process died ({cause}) while computing one of the chunks of "
                         f"{what} {chunks}; {saved}") from err
