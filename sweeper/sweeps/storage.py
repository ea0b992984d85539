"""A sweep's output folder: a Parquet dataset that survives crashes.

Layout of ``DIR``::

    _sweep.json                          metadata of the sweep (a copy of every part's)
    _parts.sha256                        SHA-256 of each part file, as written (sha256sum format)
    part-000000000000-000000004096.parquet   rollouts 0..4095, complete
    part-000000004096-000000008192.parquet   ...
    .lock                                held (flock) by the process writing the folder

A part is written to a hidden temporary name, flushed to disk, then renamed, so a
visible part is always complete; readers (``pandas.read_parquet(DIR)`` included) skip
names starting with "." or "_". Each part's schema metadata holds the sweep's metadata
as JSON under the key ``rollover_sweeper``. A part counts as done only if its bytes
have the SHA-256 recorded when it was written (so a flipped byte anywhere in it is
found), its footer reads, its row count and rollout ids match its name, its columns
are the results schema, and it belongs to the same spec (hash) and kernel sources;
anything else is deleted and recomputed on resume.

The checksum file is append-only while a sweep runs: one line per part, written and
flushed before the part is renamed into place, so a visible part always has its
checksum (a crash in between leaves a line for a part that is not there, which is
ignored). The last line of a name counts. Opening the folder for writing rewrites the
file with the lines of the parts found good.
"""

import fcntl
import hashlib
import json
import os
import re
import subprocess
from dataclasses import dataclass, field
from importlib import metadata as package_metadata
from pathlib import Path

import numpy as np
import pyarrow as pa
import pyarrow.parquet as pq

import kernels
from kernels.models import DEFAULT_MODEL, variant

from .results import METADATA_KEY, result_columns, result_schema, results_frame

FORMAT = "rollover-sweeper-results/1"
MANIFEST = "_sweep.json"
CHECKSUMS = "_parts.sha256"
LOCK = ".lock"
_OWN_FILES = (MANIFEST, CHECKSUMS, LOCK)
_PART = re.compile(r"^part-(\d{12})-(\d{12})\.parquet$")
_TEMP = re.compile(r"^\.(part-\d{12}-\d{12}\.parquet|_sweep\.json|_parts\.sha256)\.tmp-\d+$")
_CHECKSUM_LINE = re.compile(r"^([0-9a-f]{64})  (part-\d{12}-\d{12}\.parquet)$")
NO_CHECKSUM = "no SHA-256 recorded for it (_parts.sha256 lost or cut short, or an older version wrote it)"
BAD_CHECKSUM = "its bytes differ from the SHA-256 recorded when it was written (the file is corrupted)"


class SweepFolderError(ValueError):
    """The output folder cannot be used as asked (another sweep's results, foreign files, busy)."""


def part_name(first, stop):
    """File name of the part holding rollouts ``first .. stop - 1``."""
    return f"part-{first:012d}-{stop:012d}.parquet"


def metadata_json(metadata):
    """The metadata as stored in every part's schema."""
    return json.dumps(metadata, sort_keys=True).encode()


def sweep_metadata(spec, table):
    """The metadata stored with a sweep's results (a JSON-ready dict).

    Holds the spec, its hash (``RolloutTable.digest``), the number of rollouts, the
    column names, the model variant's vehicle defaults, the variant, integrator, dt and
    overturn threshold, the package and library versions, the kernel sources digest
    and, when the package runs from a git checkout, the commit.
    """
    return {
        "format": FORMAT,
        "spec_hash": table.digest,
        "n_rollouts": table.n_rollouts,
        "spec": spec.to_dict(),
        "plans": {name: {"times_s": list(map(float, p.times_s)), "left": list(map(float, p.left)),
                         "right": list(map(float, p.right))} for name, p in table.plans.items()},
        "columns": list(result_columns(table.model)),
        "vehicle_defaults": variant(table.model).defaults(),
        "option_choices": {p.name: list(p.choices) for p in variant(table.model).parameters if p.choices},
        "model_variant": table.model,
        "integrator": table.integrator,
        "dt_s": table.dt_s,
        "overturn_roll_deg": table.overturn_roll_deg,
        "package_version": _package_version(),
        "kernel_sources_digest": kernels.SOURCES_DIGEST,
        "git_commit": _git_commit(),
        "git_tree_modified": _git_tree_modified(),
        "versions": {name: _package_version(name) for name in ("numba", "numpy", "pandas", "pyarrow")},
    }


def _git_tree_modified():
    """True if tracked files differ from the recorded commit, None where git cannot tell."""
    root = Path(__file__).resolve().parents[2]
    if not (root / ".git").exists():
        return None
    try:
        done = subprocess.run(["git", "-C", str(root), "status", "--porcelain", "--untracked-files=no"],
                              capture_output=True, text=True, timeout=10, check=False)
    except (OSError, subprocess.SubprocessError):
        return None
    return bool(done.stdout.strip()) if done.returncode == 0 else None


def _package_version(name="rollover-sweeper"):
    try:
        return package_metadata.version(name)
    except package_metadata.PackageNotFoundError:
        return None


def _git_commit():
    root = Path(__file__).resolve().parents[2]
    if not (root / ".git").exists():
        return None
    try:
        done = subprocess.run(["git", "-C", str(root), "rev-parse", "HEAD"], capture_output=True,
                              text=True, timeout=10, check=False)
    except (OSError, subprocess.SubprocessError):
        return None
    commit = done.stdout.strip()
    return commit if done.returncode == 0 and re.fullmatch(r"[0-9a-f]{40}", commit) else None


@dataclass
class Part:
    """A part file found in a folder; ``problem`` is None when it is complete and ours."""

    path: Path
    first: int
    stop: int
    problem: str = None
    sha256: str = None  # as recorded when the part was written

    @property
    def n_rows(self):
        return self.stop - self.first


@dataclass
class FolderScan:
    """What a sweep folder holds."""

    path: Path
    metadata: dict = None
    parts: list = field(default_factory=list)  # complete parts, sorted, disjoint
    damaged: list = field(default_factory=list)  # parts with a problem
    temporary: list = field(default_factory=list)  # leftovers of interrupted writes
    foreign: list = field(default_factory=list)  # files that are no sweep's

    @property
    def n_done(self):
        return sum(part.n_rows for part in self.parts)

    def covered(self):
        return [(part.first, part.stop) for part in self.parts]


def file_sha256(path):
    """Hex SHA-256 of a file's bytes."""
    digest = hashlib.sha256()
    with open(path, "rb") as handle:
        for block in iter(lambda: handle.read(1 << 20), b""):
            digest.update(block)
    return digest.hexdigest()


def read_checksums(path):
    """{part name: hex SHA-256} from a folder's checksum file (the last entry of a name wins).

    Lines that do not parse (the tail of a write cut short) are skipped: their part
    then has no checksum and is redone.
    """
    try:
        text = (Path(path) / CHECKSUMS).read_text(errors="replace")
    except FileNotFoundError:
        return {}
    except OSError as err:
        raise SweepFolderError(f"{Path(path) / CHECKSUMS} is unreadable ({err})") from None
    checksums = {}
    for line in text.splitlines():
        match = _CHECKSUM_LINE.match(line)
        if match:
            checksums[match[2]] = match[1]
    return checksums


def _checksum_line(name, sha256):
    return f"{sha256}  {name}\n"


def check_part(path, first, stop, spec_hash, kernel_digest, sha256=None, model=DEFAULT_MODEL):
    """None if the part at ``path`` is complete, intact and belongs to the sweep; else the problem.

    ``sha256`` is the checksum recorded when the part was written (None: none recorded);
    ``model`` is the sweep's model variant, whose results schema the part must have.
    """
    try:
        parquet = pq.ParquetFile(path, page_checksum_verification=True)
        rows = parquet.metadata.num_rows
        schema = parquet.schema_arrow
    except (OSError, pa.ArrowException) as err:
        return f"unreadable footer ({err})"
    if rows != stop - first:
        return f"holds {rows} rows, its name says {stop - first}"
    if not schema.remove_metadata().equals(result_schema(model)):
        return "its columns are not the results schema"
    try:
        meta = json.loads((schema.metadata or {}).get(METADATA_KEY, b"{}"))
    except ValueError:
        return "unreadable metadata"
    if meta.get("spec_hash") != spec_hash:
        return "belongs to another spec"
    if meta.get("kernel_sources_digest") != kernel_digest:
        return "was computed by other kernel sources"
    try:
        ids = parquet.read(columns=["rollout_id"]).column(0).to_numpy()
    except (OSError, pa.ArrowException) as err:
        return f"unreadable rollout ids ({err})"
    if not np.array_equal(ids, np.arange(first, stop)):
        return "its rollout ids do not match its name"
    # last, so that the checks above name what is wrong where they can
    return checksum_problem(path, sha256)


def checksum_problem(path, sha256):
    """None if the file at ``path`` has the SHA-256 ``sha256`` recorded when it was written; else
    the problem (``NO_CHECKSUM`` when none was recorded, ``BAD_CHECKSUM`` when the bytes differ)."""
    if sha256 is None:
        return NO_CHECKSUM
    try:
        if file_sha256(path) != sha256:
            return BAD_CHECKSUM
    except OSError as err:
        return f"unreadable ({err})"
    return None


def scan_folder(path, metadata=None):
    """Inspect a sweep folder; parts are checked against ``metadata`` (default: the folder's).

    Overlapping parts cannot come from one sweep; the later-starting one is marked damaged.
    """
    path = Path(path)
    scan = FolderScan(path)
    if not path.is_dir():
        return scan
    found = []
    for entry in sorted(path.iterdir()):
        match = _PART.match(entry.name)
        if entry.name in _OWN_FILES:
            continue
        if not _ours(entry):
            scan.foreign.append(entry)
        elif match:
            found.append(Part(entry, int(match[1]), int(match[2])))
        else:
            scan.temporary.append(entry)
    scan.metadata = read_manifest(path)
    reference = metadata or scan.metadata or _metadata_of_parts(found)
    if reference is None:
        scan.damaged = [_with_problem(p, "no sweep metadata in the folder") for p in found]
        return scan
    scan.metadata = scan.metadata or reference
    checksums = read_checksums(path)
    n_rollouts = reference["n_rollouts"]
    end = 0
    for part in found:
        if not part.first < part.stop <= n_rollouts:
            part.problem = f"outside the sweep's {n_rollouts} rollouts"
        elif part.first < end:
            part.problem = "overlaps an earlier part"
        else:
            part.sha256 = checksums.get(part.path.name)
            part.problem = check_part(part.path, part.first, part.stop, reference["spec_hash"],
                                      reference["kernel_sources_digest"], part.sha256,
                                      reference.get("model_variant", DEFAULT_MODEL))
        if part.problem is None:
            scan.parts.append(part)
            end = part.stop
        else:
            scan.damaged.append(part)
    return scan


def _with_problem(part, problem):
    part.problem = problem
    return part


def _metadata_of_parts(parts):
    for part in parts:
        try:
            meta = pq.read_schema(part.path).metadata or {}
            return json.loads(meta[METADATA_KEY])
        except (OSError, pa.ArrowException, KeyError, ValueError):
            continue
    return None


def read_manifest(path):
    """The folder's ``_sweep.json`` as a dict, or None if it has none."""
    try:
        return json.loads((Path(path) / MANIFEST).read_text())
    except FileNotFoundError:
        return None
    except (OSError, ValueError) as err:
        raise SweepFolderError(f"{Path(path) / MANIFEST} is unreadable ({err}); "
                               f"use --overwrite to start the sweep afresh") from None


def missing_ranges(covered, n_rollouts):
    """The ranges [first, stop) of 0..n_rollouts-1 not in the sorted, disjoint ``covered``."""
    missing, position = [], 0
    for first, stop in covered:
        if first > position:
            missing.append((position, first))
        position = max(position, stop)
    if position < n_rollouts:
        missing.append((position, n_rollouts))
    return missing


class SweepFolder:
    """An output folder opened for writing one sweep: locked, checked, cleaned.

    Use it in a ``with`` block (the lock is released on exit). Refuses
    (SweepFolderError) a folder holding files that are no sweep's, a folder another
    process is writing, and one holding another spec's results or results of other
    kernel sources. ``overwrite`` deletes every part first (files that are no sweep's
    are never deleted).
    """

    def __init__(self, path, metadata, overwrite=False):
        self.path = Path(path)
        self.metadata = metadata
        _refuse_foreign_files(self.path)
        self.path.mkdir(parents=True, exist_ok=True)
        self._lock = open(self.path / LOCK, "a+")
        try:
            fcntl.flock(self._lock, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except BlockingIOError:
            self._lock.close()
            raise SweepFolderError(f"{self.path} is being written by another sweep process") from None
        try:
            self.scan = self._prepare(overwrite)
        except BaseException:
            self.close()
            raise

    KIND = "sweep"
    """What the folder holds, as its refusals name it."""
    FOREIGN_PROBLEMS = ("belongs to another spec", "was computed by other kernel sources")
    """Part problems that mean the parts are another run's, not damage to redo."""

    def _scan(self):
        """The parts already in the folder (a subclass checks its own kind of part)."""
        return scan_folder(self.path, self.metadata)

    def _refusal_message(self, previous):
        """Why the folder's earlier manifest ``previous`` refuses this run."""
        return _refusal(self.path, previous, self.metadata)

    def _prepare(self, overwrite):
        _refuse_foreign_files(self.path)
        scan = self._scan()
        previous = read_manifest(self.path)
        if previous is not None and _identity(previous) != _identity(self.metadata) and not overwrite:
            raise SweepFolderError(self._refusal_message(previous))
        if previous is None and scan.damaged and not overwrite:
            if {part.problem for part in scan.damaged} & set(self.FOREIGN_PROBLEMS):
                raise SweepFolderError(f"{self.path} holds parts of another {self.KIND}; use --overwrite "
                                       f"to replace them or choose another folder")
        if overwrite:
            for part in scan.parts + scan.damaged:
                part.path.unlink()
            scan.parts, scan.damaged = [], []
        for leftover in scan.temporary + [part.path for part in scan.damaged]:
            leftover.unlink(missing_ok=True)
        self._write_atomically(self.path / MANIFEST, json.dumps(self.metadata, indent=1).encode())
        self.write_checksums(scan.parts)
        return scan

    def write_checksums(self, parts):
        """Rewrite the checksum file with the recorded SHA-256 of ``parts`` (the parts found good)."""
        self._write_atomically(self.path / CHECKSUMS, "".join(
            _checksum_line(part.path.name, part.sha256) for part in parts).encode())

    def write_part(self, first, stop, parquet, sha256=None):
        """Record the SHA-256 of the Parquet bytes of rollouts ``first .. stop - 1``
        (computed here unless given), then write them as a part (temporary name, fsync,
        rename); return the part's path."""
        target = self.path / part_name(first, stop)
        sha256 = sha256 or hashlib.sha256(parquet).hexdigest()
        # checksum first: a part visible under its name always has one, whenever the run dies
        with open(self.path / CHECKSUMS, "a") as log:
            log.write(_checksum_line(target.name, sha256))
            log.flush()
            os.fsync(log.fileno())
        self._write_atomically(target, parquet)
        return target

    def _write_atomically(self, target, content):
        temporary = target.with_name(f".{target.name}.tmp-{os.getpid()}")
        try:
            with open(temporary, "wb") as handle:
                handle.write(content)
                handle.flush()
                os.fsync(handle.fileno())
            os.replace(temporary, target)
        except BaseException:
            # Ctrl-C or a full disk mid-write: no leftover (a SIGKILL's is removed on resume)
            temporary.unlink(missing_ok=True)
            raise
        directory = os.open(self.path, os.O_RDONLY)
        try:
            os.fsync(directory)
        finally:
            os.close(directory)

    def close(self):
        if not self._lock.closed:
            fcntl.flock(self._lock, fcntl.LOCK_UN)
            self._lock.close()

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()


def _refuse_foreign_files(path):
    if not path.is_dir():
        return
    foreign = sorted(entry.name for entry in path.iterdir() if not _ours(entry))
    if foreign:
        raise SweepFolderError(f"{path} holds files that are not a sweep's ({', '.join(foreign[:5])}); "
                               f"choose an empty or new folder for --out")


def _ours(entry):
    if entry.name in _OWN_FILES or _TEMP.match(entry.name):
        return True
    return bool(_PART.match(entry.name)) and entry.is_file()


def _identity(metadata):
    return metadata.get("spec_hash"), metadata.get("kernel_sources_digest")


def _refusal(path, previous, current):
    for key, label in (("model_variant", "model variant"), ("integrator", "integrator"), ("dt_s", "dt_s")):
        if key in previous and previous[key] != current[key]:
            return (f"{path} holds results computed with {label} {previous[key]!r}; this sweep uses "
                    f"{current[key]!r}. Use --overwrite to replace them, or choose another folder")
    if previous.get("spec_hash") == current["spec_hash"]:
        return (f"{path} holds results of this spec computed by other kernel sources "
                f"(digest {previous.get('kernel_sources_digest')}, this installation "
                f"{current['kernel_sources_digest']}); resuming would mix two kernel versions. "
                f"Use --overwrite to recompute, or choose another folder")
    name = previous.get("spec", {}).get("name", "?")
    return (f"{path} holds results of another spec ({name!r}, hash {str(previous.get('spec_hash'))[:12]}, "
            f"{previous.get('n_rollouts')} rollouts); this spec is {current['spec']['name']!r} "
            f"(hash {current['spec_hash'][:12]}, {current['n_rollouts']} rollouts). "
            f"Use --overwrite to replace them, or choose another folder")


def load_results(path, allow_partial=False):
    """Read a sweep folder: (results DataFrame sorted by rollout_id, metadata dict).

    Only complete, intact parts are read (each checked against its recorded SHA-256).
    Raises SweepFolderError if the folder holds no sweep, if a part is damaged (the
    message names it) and ``allow_partial`` is false, or if rollouts are missing and
    ``allow_partial`` is false.
    """
    path = Path(path)
    if not path.is_dir():
        raise FileNotFoundError(f"no sweep folder at {path}")
    scan = scan_folder(path)
    if scan.metadata is None:
        raise SweepFolderError(f"{path} holds no sweep results ({MANIFEST} and parts missing)")
    n_rollouts = scan.metadata["n_rollouts"]
    if scan.damaged and not allow_partial:
        part = scan.damaged[0]
        others = f" (and {len(scan.damaged) - 1} more damaged parts)" if len(scan.damaged) > 1 else ""
        raise SweepFolderError(f"{part.path}: {part.problem}{others}; run the same spec again to redo it, "
                               f"or pass allow_partial=True to read the intact parts")
    if scan.n_done != n_rollouts and not allow_partial:
        raise SweepFolderError(
            f"{path} holds {scan.n_done} of {n_rollouts} rollouts ({len(scan.damaged)} damaged parts); "
            f"run the same spec again to finish it, or pass allow_partial=True")
    tables = [pq.read_table(part.path).replace_schema_metadata(None) for part in scan.parts]
    empty = result_schema(scan.metadata.get("model_variant", DEFAULT_MODEL)).empty_table()
    table = pa.concat_tables(tables) if tables else empty
    return results_frame(table), scan.metadata


def status_counts(scan):
    """Rollouts per status over the complete parts of a FolderScan: {status: count}."""
    counts = {}
    for part in scan.parts:
        column = pq.read_table(part.path, columns=["status"]).column(0)
        for entry in column.value_counts().to_pylist():
            counts[entry["values"]] = counts.get(entry["values"], 0) + entry["counts"]
    return counts
