"""One chunk of a sweep: the task a worker receives, and what it computes.

A chunk is a range of consecutive rollout ids, run as one kernel batch. The parent
packs it (``ChunkTask``); the worker runs it and returns its results already encoded
as a Parquet file (``ChunkResult``), so the parent only has bytes to write. Only the
parent touches the output folder: workers need no shared disk, and a worker left
behind by a killed parent can never write there.
"""

import hashlib
from dataclasses import dataclass

import numpy as np

import kernels

from ..model.rollout import PackedBatch
from ..run.simulation import run_packed
from .results import encode_part, results_table


class ChunkFailed(RuntimeError):
    """A chunk raised in its worker; the message names the chunk's rollout ids."""


@dataclass
class ChunkTask:
    """Everything a worker needs to compute rollouts ``first .. stop - 1``."""

    first: int
    stop: int
    packed: PackedBatch
    maneuver_code: np.ndarray
    maneuver_names: tuple
    dt_s: float
    overturn_roll_deg: float
    n_threads: int
    kernel_digest: str  # kernels.SOURCES_DIGEST of the parent
    metadata_json: bytes  # the sweep's metadata, stored in the part

    @property
    def label(self):
        return f"rollouts {self.first}..{self.stop - 1}"


@dataclass
class ChunkResult:
    """A computed chunk: rollouts ``first .. stop - 1`` as the bytes of a Parquet part and
    their SHA-256 (hex), recorded with the part to find corruption on disk later."""

    first: int
    stop: int
    parquet: bytes
    sha256: str


def compute_chunk(task):
    """Run a ChunkTask on ``task.n_threads`` Numba threads; return its ChunkResult.

    Refuses to run if this process's kernel sources differ from the parent's (a worker
    on another installation, or sources edited mid-sweep): a sweep never mixes kernels.
    """
    if task.kernel_digest != kernels.SOURCES_DIGEST:
        raise ChunkFailed(f"chunk of {task.label}: this worker's kernel sources (digest "
                          f"{kernels.SOURCES_DIGEST}) are not the sweep's ({task.kernel_digest})")
    try:
        raw = run_packed(task.packed, task.dt_s, task.overturn_roll_deg, n_threads=task.n_threads)
        table = results_table(task.first, task.packed, task.maneuver_code, task.maneuver_names,
                              raw, task.dt_s)
        parquet = encode_part(table, task.metadata_json)
        return ChunkResult(task.first, task.stop, parquet, hashlib.sha256(parquet).hexdigest())
    except Exception as err:
        raise ChunkFailed(f"chunk of {task.label} failed: {type(err).__name__}: {err}") from err
