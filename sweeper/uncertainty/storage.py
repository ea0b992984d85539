"""An uncertainty study's folder: the samples as resumable Parquet parts, then the analyses.

Layout of ``DIR``::

    _uncertainty.json          the study's metadata (spec, design digest, versions)
    samples/                   the per-sample results, a parts folder like a sweep's:
        _sweep.json            the same metadata
        _parts.sha256          SHA-256 of each part as written (checked like a sweep's parts)
        part-000000000000-000000000512.parquet   samples 0..511 (one row per sample and maneuver)
        .lock                  held (flock) by the process writing the study
    distribution.parquet, cdf.parquet, probabilities.parquet, sobol.parquet, morris.parquet,
    summary.md, figures/*.png  the analyses (rewritten by every run)

The parts machinery is the sweeps' (``sweeper.sweeps.storage``): parts written to a
hidden name, fsynced and renamed; a lock; resume computes only the missing samples
whatever the chunk size; a folder of another study (or kernel sources) is refused
unless ``overwrite``; a folder holding files that are not a study's is always refused,
and so is a sweep's results folder.
"""

import json
from pathlib import Path

import numpy as np
import pyarrow as pa
import pyarrow.parquet as pq

import kernels

from ..model.rollout import resolve_integrator
from ..model.thesis_vehicle import thesis_defaults
from ..sweeps.results import METADATA_KEY
from ..sweeps.storage import (
    _PART,
    CHECKSUMS,
    LOCK,
    MANIFEST,
    FolderScan,
    Part,
    SweepFolder,
    SweepFolderError,
    _git_commit,
    _git_tree_modified,
    _package_version,
    checksum_problem,
    read_checksums,
)

FORMAT = "rollover-sweeper-uncertainty/1"
STUDY_MANIFEST = "_uncertainty.json"
SAMPLES = "samples"


def study_metadata(spec, design, response):
    """The metadata stored with a study (JSON-ready): its identity, spec, schema and versions."""
    schema = response.schema(spec)
    return {
        "format": FORMAT,
        "spec_hash": spec.digest(design.values),
        "n_samples": design.n_samples,
        "rows_per_sample": response.rows_per_sample(spec),
        "spec": spec.to_dict(),
        "columns": schema.names,
        "vehicle_defaults": thesis_defaults(),
        "model_variant": "thesis",
        "integrator": resolve_integrator("thesis"),
        "dt_s": spec.dt_s,
        "overturn_roll_deg": spec.overturn_roll_deg,
        "package_version": _package_version(),
        "kernel_sources_digest": kernels.SOURCES_DIGEST,
        "git_commit": _git_commit(),
        "git_tree_modified": _git_tree_modified(),
        "versions": {name: _package_version(name)
                     for name in ("numba", "numpy", "pandas", "pyarrow", "scipy", "SALib")},
    }


def encode_samples_part(table, metadata_json):
    """A samples table as the bytes of a Parquet file carrying the study's metadata."""
    sink = pa.BufferOutputStream()
    pq.write_table(table.replace_schema_metadata({METADATA_KEY: metadata_json}), sink, compression="zstd",
                   write_page_checksum=True)
    return sink.getvalue().to_pybytes()


def check_samples_part(path, first, stop, metadata, schema, sha256=None):
    """None if the part at ``path`` is complete, intact and belongs to the study; else the problem.

    ``sha256`` is the checksum recorded in ``samples/_parts.sha256`` when the part was
    written (None: none recorded, and the part is redone), checked as a sweep's part's.
    """
    try:
        parquet = pq.ParquetFile(path, page_checksum_verification=True)
        rows = parquet.metadata.num_rows
        found = parquet.schema_arrow
    except (OSError, pa.ArrowException) as err:
        return f"unreadable footer ({err})"
    per_sample = metadata["rows_per_sample"]
    if rows != (stop - first) * per_sample:
        return f"holds {rows} rows, its name says {(stop - first) * per_sample}"
    if not found.remove_metadata().equals(schema):
        return "its columns are not the study's"
    try:
        meta = json.loads((found.metadata or {}).get(METADATA_KEY, b"{}"))
    except ValueError:
        return "unreadable metadata"
    if meta.get("format") != FORMAT or meta.get("spec_hash") != metadata["spec_hash"]:
        return "belongs to another study"
    if meta.get("kernel_sources_digest") != metadata["kernel_sources_digest"]:
        return "was computed by other kernel sources"
    try:
        ids = parquet.read(columns=["sample_id"]).column(0).to_numpy()
    except (OSError, pa.ArrowException) as err:
        return f"unreadable sample ids ({err})"
    if not np.array_equal(ids, np.repeat(np.arange(first, stop), per_sample)):
        return "its sample ids do not match its name"
    # last, so that the checks above name what is wrong where they can
    return checksum_problem(path, sha256)


def scan_samples(path, metadata, schema):
    """What a samples folder holds, its parts checked against ``metadata`` (a FolderScan)."""
    path = Path(path)
    scan = FolderScan(path, metadata)
    if not path.is_dir():
        return scan
    checksums = read_checksums(path)
    end = 0
    for entry in sorted(path.iterdir()):
        if entry.name in (MANIFEST, CHECKSUMS, LOCK) or entry.name.startswith("_"):
            continue  # the folder's own files (the sweeps' storage may add more, such as checksums)
        match = _PART.match(entry.name)
        if not match:
            scan.temporary.append(entry)  # foreign files were refused before
            continue
        part = Part(entry, int(match[1]), int(match[2]))
        if not part.first < part.stop <= metadata["n_samples"]:
            part.problem = f"outside the study's {metadata['n_samples']} samples"
        elif part.first < end:
            part.problem = "overlaps an earlier part"
        else:
            part.sha256 = checksums.get(part.path.name)
            part.problem = check_samples_part(part.path, part.first, part.stop, metadata, schema, part.sha256)
        if part.problem is None:
            scan.parts.append(part)
            end = part.stop
        else:
            scan.damaged.append(part)
    return scan


class SamplesFolder(SweepFolder):
    """``DIR/samples`` opened for writing one study: the sweeps' locked, atomic parts folder,
    with the study's part check in place of the sweep's."""

    def __init__(self, path, metadata, schema, overwrite=False):
        self.schema = schema
        super().__init__(path, metadata, overwrite)

    KIND = "study"
    FOREIGN_PROBLEMS = ("belongs to another study", "was computed by other kernel sources")

    def _scan(self):
        return scan_samples(self.path, self.metadata, self.schema)

    def _refusal_message(self, previous):
        return refusal(self.path.parent, previous, self.metadata)

    def write_manifest(self, target, metadata):
        """Write a JSON file atomically (the study's ``_uncertainty.json``)."""
        self._write_atomically(Path(target), json.dumps(metadata, indent=1).encode())


def check_study_folder(path, metadata, overwrite):
    """Refuse, before anything is written, a folder that is not this study's to write."""
    path = Path(path)
    if not path.exists():
        return
    if not path.is_dir():
        raise SweepFolderError(f"{path} is not a folder; choose a new or empty folder for --out")
    entries = sorted(entry.name for entry in path.iterdir())
    if not entries:
        return
    if STUDY_MANIFEST not in entries:
        kind = "a sweep's results" if MANIFEST in entries else "files that are not an uncertainty study's"
        raise SweepFolderError(f"{path} holds {kind} ({', '.join(entries[:5])}); choose an empty or "
                               f"new folder for --out")
    previous = read_study_manifest(path)
    if previous.get("format") != FORMAT:
        raise SweepFolderError(f"{path / STUDY_MANIFEST} is not an uncertainty study's manifest; "
                               f"choose an empty or new folder for --out")
    if _identity(previous) != _identity(metadata) and not overwrite:
        raise SweepFolderError(refusal(path, previous, metadata))


def read_study_manifest(path):
    try:
        return json.loads((Path(path) / STUDY_MANIFEST).read_text())
    except (OSError, ValueError) as err:
        raise SweepFolderError(f"{Path(path) / STUDY_MANIFEST} is unreadable ({err}); use --overwrite "
                               f"to start the study afresh") from None


def _identity(metadata):
    return metadata.get("format"), metadata.get("spec_hash"), metadata.get("kernel_sources_digest")


def refusal(path, previous, current):
    if previous.get("spec_hash") == current["spec_hash"] and previous.get("format") == FORMAT:
        return (f"{path} holds this study computed by other kernel sources (digest "
                f"{previous.get('kernel_sources_digest')}, this installation {current['kernel_sources_digest']}); "
                f"use --overwrite to recompute, or choose another folder")
    name = previous.get("spec", {}).get("name", "?")
    return (f"{path} holds another study ({name!r}, hash {str(previous.get('spec_hash'))[:12]}, "
            f"{previous.get('n_samples')} samples); this one is {current['spec']['name']!r} (hash "
            f"{current['spec_hash'][:12]}, {current['n_samples']} samples). Use --overwrite to replace it, "
            f"or choose another folder")


def load_samples(path, allow_partial=False):
    """Read a study folder's samples: (DataFrame sorted by sample_id, metadata)."""
    path = Path(path)
    if not (path / STUDY_MANIFEST).is_file():
        raise SweepFolderError(f"{path} holds no uncertainty study ({STUDY_MANIFEST} missing)")
    metadata = read_study_manifest(path)
    schema = pa.schema([(f.name, f.type) for f in _schema_of(metadata, path)])
    scan = scan_samples(path / SAMPLES, metadata, schema)
    if scan.damaged and not allow_partial:
        part = scan.damaged[0]
        others = f" (and {len(scan.damaged) - 1} more damaged parts)" if len(scan.damaged) > 1 else ""
        raise SweepFolderError(f"{part.path}: {part.problem}{others}; run the same spec again to redo it, "
                               f"or pass allow_partial=True to read the intact parts")
    done = sum(part.n_rows for part in scan.parts)
    if done != metadata["n_samples"] and not allow_partial:
        raise SweepFolderError(f"{path} holds {done} of {metadata['n_samples']} samples; run the same spec "
                               f"again to finish it, or pass allow_partial=True")
    tables = [pq.read_table(part.path).replace_schema_metadata(None) for part in scan.parts]
    table = pa.concat_tables(tables) if tables else schema.empty_table()
    return table.to_pandas(), metadata


def _schema_of(metadata, path):
    for part in sorted((path / SAMPLES).glob("part-*.parquet")):
        try:
            schema = pq.read_schema(part)
        except (OSError, pa.ArrowException):
            continue
        if schema.names == metadata["columns"]:
            return schema.remove_metadata()
    raise SweepFolderError(f"{path} holds no readable samples part")
