"""Run an uncertainty study: draw the design, compute the samples in chunks, analyse.

``run_uncertainty(spec, out)`` writes the study folder (``sweeper.uncertainty.storage``),
resuming what is there; ``uncertainty_samples(spec)`` computes the samples in memory.
Chunks (consecutive sample ids) run through the sweeps' workers (loky processes or a
Dask cluster, ``sweeper.run.parallel``). Each sample's result depends only on its
parameter values (the critical-throttle search is per configuration, and the kernel
computes each rollout independently of its batch), and the design is drawn from the
spec in the parent, so the tables are bit-identical whatever ``n_jobs``, the chunk
size or the backend.
"""

import sys
import time
from dataclasses import dataclass
from pathlib import Path

import pyarrow as pa
import pyarrow.parquet as pq
from tqdm import tqdm

import kernels

from ..run.parallel import warm_kernel
from ..run.progress import progress_enabled
from ..sweeps.chunks import ChunkFailed
from ..sweeps.storage import metadata_json, missing_ranges
from ..sweeps.sweeping import _check_backend, _fit, _parallelism, chunk_ranges, compute_chunks
from .responses import response_named
from .sampling import draw_design
from .storage import (
    SAMPLES,
    STUDY_MANIFEST,
    SamplesFolder,
    check_study_folder,
    encode_samples_part,
    load_samples,
    study_metadata,
)

MAX_AUTO_CHUNK = 512
"""Largest automatic chunk, samples: big enough that every search round fills the kernel's lane
blocks, small enough for a live progress bar and little work lost to a crash."""

CHUNKS_PER_WORKER = 8


@dataclass(frozen=True)
class UncertaintyReport:
    """What ``run_uncertainty`` did: samples computed and reused, rollouts run, timings (s)."""

    folder: Path
    n_samples: int
    n_computed: int
    n_reused: int
    damaged_parts: tuple
    n_rollouts: int
    elapsed_s: float
    compute_s: float
    workers: str
    chunk_size: int
    analysis: object = None


@dataclass
class SamplesTask:
    """Everything a worker needs to compute samples ``first .. stop - 1``."""

    first: int
    stop: int
    values: object  # ndarray (stop - first, D), parameter values
    spec: object
    n_threads: int
    kernel_digest: str
    metadata_json: bytes

    @property
    def label(self):
        return f"samples {self.first}..{self.stop - 1}"


@dataclass
class SamplesResult:
    """Computed samples ``first .. stop - 1`` as the bytes of a Parquet part."""

    first: int
    stop: int
    parquet: bytes


def compute_samples(task):
    """Compute a SamplesTask; return its SamplesResult."""
    if task.kernel_digest != kernels.SOURCES_DIGEST:
        raise ChunkFailed(f"chunk of {task.label}: this worker's kernel sources (digest "
                          f"{kernels.SOURCES_DIGEST}) are not the study's ({task.kernel_digest})")
    try:
        response = response_named(task.spec.response)
        table = response.evaluate(task.spec, task.first, task.values, task.n_threads)
        return SamplesResult(task.first, task.stop, encode_samples_part(table, task.metadata_json))
    except Exception as err:
        raise ChunkFailed(f"chunk of {task.label} failed: {type(err).__name__}: {err}") from err


def prepare(spec):
    """Draw the design and check every sample (ValueError naming the first bad one)."""
    response = response_named(spec.response)
    design = draw_design(spec)
    response.check_samples(spec, design.values)
    return response, design


def run_uncertainty(spec, out, *, n_jobs=None, backend="loky", scheduler=None, progress=None,
                    overwrite=False, analyse=True, figures=True, record=None, compute=compute_samples):
    """Run ``spec`` into the folder ``out``, computing only the samples not already there.

    Everything (spec, design, every sample's parameters, the folder, the backend) is
    checked before anything is written. Complete chunks stay on disk if the run is
    interrupted; running again finishes the study with exactly the table an
    uninterrupted run writes. Then (``analyse``) the Monte Carlo or SALib analysis is
    written beside the samples (``sweeper.uncertainty.analysis``), each table carrying the
    provenance ``record`` in its footer (default: made by ``sweeper uncertainty``).

    Returns
    -------
    UncertaintyReport

    Raises
    ------
    ValueError
        Bad input, naming the field; an unusable folder (SweepFolderError).
    ChunkFailed, WorkerDied
        A chunk raised, or a worker died; completed chunks are kept.
    """
    started = time.perf_counter()
    response, design = prepare(spec)
    _check_backend(backend, n_jobs, scheduler)
    metadata = study_metadata(spec, design, response)
    out = Path(out)
    check_study_folder(out, metadata, overwrite)
    if spec.response == "critical_speed":
        warm_kernel()
    with _parallelism(backend, n_jobs, scheduler) as workers, \
            SamplesFolder(out / SAMPLES, metadata, response.schema(spec), overwrite) as folder:
        folder.write_manifest(out / STUDY_MANIFEST, metadata)
        scan = folder.scan
        size = chunk_size(spec, design.n_samples, workers.n_workers * workers.n_threads)
        ranges = chunk_ranges(missing_ranges(scan.covered(), design.n_samples), size)
        workers = _fit(workers, n_jobs, len(ranges))
        with SamplesProgress(design.n_samples, scan.n_done, progress_enabled(progress)) as bar:
            if scan.n_done:
                bar.note(f"resuming {out}: {scan.n_done} of {design.n_samples} samples done")
            for part in scan.damaged:
                bar.note(f"redoing {part.path.name}: {part.problem}")
            compute_started = time.perf_counter()
            run_chunks(spec, design, metadata, ranges, workers,
                       lambda result: folder.write_part(result.first, result.stop, result.parquet), bar,
                       saved=f"completed chunks are in {folder.path}; run again to resume", compute=compute)
            compute_s = time.perf_counter() - compute_started
        result = None
        if analyse:
            from .analysis import analyse_folder

            result = analyse_folder(out, spec, design, figures=figures, record=record)
    frame, _ = load_samples(out)
    n_rollouts = int(frame["n_rollouts"].sum()) if "n_rollouts" in frame else 0
    return UncertaintyReport(out, design.n_samples, design.n_samples - scan.n_done, scan.n_done,
                             tuple(p.path.name for p in scan.damaged), n_rollouts,
                             time.perf_counter() - started, compute_s, workers.describe(), size, result)


def uncertainty_samples(spec, *, n_jobs=None, backend="loky", scheduler=None, progress=None):
    """Compute every sample of ``spec`` in memory; return (samples DataFrame, Design)."""
    response, design = prepare(spec)
    _check_backend(backend, n_jobs, scheduler)
    metadata = study_metadata(spec, design, response)
    if spec.response == "critical_speed":
        warm_kernel()
    results = {}
    with _parallelism(backend, n_jobs, scheduler) as workers:
        size = chunk_size(spec, design.n_samples, workers.n_workers * workers.n_threads)
        ranges = chunk_ranges([(0, design.n_samples)], size)
        workers = _fit(workers, n_jobs, len(ranges))
        with SamplesProgress(design.n_samples, 0, progress_enabled(progress)) as bar:
            run_chunks(spec, design, metadata, ranges, workers,
                       lambda result: results.__setitem__(result.first, result.parquet), bar,
                       saved="nothing was saved (no output folder)")
    tables = [_decode(results.pop(first)) for first in sorted(results)]
    return pa.concat_tables(tables).to_pandas(), design


def _decode(data):
    return pq.read_table(pa.BufferReader(data)).replace_schema_metadata(None)


def chunk_size(spec, n_samples, n_cores):
    """Samples per chunk: the spec's, else about CHUNKS_PER_WORKER chunks per core, 16..512."""
    if spec.chunk_size is not None:
        return int(spec.chunk_size)
    target = -(-n_samples // (CHUNKS_PER_WORKER * max(1, n_cores)))
    return max(16, min(MAX_AUTO_CHUNK, target))


def run_chunks(spec, design, metadata, ranges, workers, on_result, bar, saved, compute=compute_samples):
    stored = metadata_json(metadata)
    tasks = (SamplesTask(first, stop, design.values[first:stop], spec, workers.n_threads,
                         kernels.SOURCES_DIGEST, stored) for first, stop in ranges)
    compute_chunks(compute, tasks, workers, on_result, bar, saved, "samples")


class SamplesProgress:
    """A sample counter on stderr (the sweeps' bar counts rollouts)."""

    def __init__(self, total, done, enabled):
        self.enabled = enabled
        self._bar = tqdm(total=total, initial=done, unit=" samples", file=sys.stderr, disable=not enabled,
                         delay=0.5, dynamic_ncols=True, smoothing=0.1, desc="uncertainty")

    def advance(self, n):
        self._bar.update(n)

    def note(self, text):
        if self.enabled:
            self._bar.write(text, file=sys.stderr)

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self._bar.close()
