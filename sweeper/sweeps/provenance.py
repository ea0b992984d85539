"""Provenance of an output: what made a table, a figure set or a trajectory, and with what.

Every Parquet file a study or ``sweeper simulate --trajectory`` writes carries, as JSON
under the schema metadata key ``rollover_sweeper`` (the key of a sweep's parts), the
record ``provenance`` returns: the package version, the git commit and whether the
tree differed from it, the kernel sources digest, the model variant, integrator,
step and overturn angle, the vehicle defaults, the arguments of what was run, the
library versions and the time. The facts a sweep's metadata holds are gathered by
``sweeper.sweeps.storage``; this module reuses its functions.
"""

import datetime
import json
from pathlib import Path

import pyarrow as pa
import pyarrow.parquet as pq

import kernels
from kernels.models import DEFAULT_MODEL, variant

from ..model.rollout import resolve_integrator
from ..model.thesis_vehicle import THESIS_DT_S
from ..run.simulation import DEFAULT_OVERTURN_ROLL_DEG
from .storage import _git_commit, _git_tree_modified, _package_version

FORMAT = "rollover-sweeper-output/1"
METADATA_KEY = b"rollover_sweeper"
LIBRARIES = ("numba", "numpy", "pandas", "pyarrow", "matplotlib")


def provenance(made_by, arguments, model=DEFAULT_MODEL, integrator=None, dt_s=THESIS_DT_S,
               overturn_roll_deg=DEFAULT_OVERTURN_ROLL_DEG):
    """The provenance record (a JSON-ready dict) of an output.

    Parameters
    ----------
    made_by : str
        What wrote it, e.g. "studies.rollover_envelope" or "sweeper simulate".
    arguments : dict
        Its arguments, JSON-ready (units in the names).
    model, integrator : str
        Model variant and integrator (None: the variant's default).
    dt_s : float
        Integrator step, s.
    overturn_roll_deg : float
        |roll| counted as overturned, deg.
    """
    return {
        "format": FORMAT,
        "made_by": made_by,
        "arguments": arguments,
        "package_version": _package_version(),
        "git_commit": _git_commit(),
        "git_tree_modified": _git_tree_modified(),
        "kernel_sources_digest": kernels.SOURCES_DIGEST,
        "model_variant": model,
        "integrator": resolve_integrator(model, integrator),
        "dt_s": float(dt_s),
        "overturn_roll_deg": float(overturn_roll_deg),
        "vehicle_defaults": variant(model).defaults(),
        "versions": {name: _package_version(name) for name in LIBRARIES},
        "created_utc": datetime.datetime.now(datetime.UTC).isoformat(timespec="seconds"),
    }


def write_parquet(frame, path, record):
    """Write ``frame`` (no index) to ``path`` with ``record`` in the Parquet footer; return the path."""
    table = pa.Table.from_pandas(frame, preserve_index=False)
    metadata = {**(table.schema.metadata or {}), METADATA_KEY: json.dumps(record).encode()}
    pq.write_table(table.replace_schema_metadata(metadata), path)
    return Path(path)


def read_provenance(path):
    """The provenance record in a Parquet file's footer (None if it has none)."""
    metadata = pq.read_schema(path).metadata or {}
    return json.loads(metadata[METADATA_KEY]) if METADATA_KEY in metadata else None


def markdown_header(record):
    """Markdown lines (a list) saying what made a report, for its top."""
    versions = ", ".join(f"{name} {value}" for name, value in record["versions"].items())
    commit = record["git_commit"]
    git = ("not a git checkout" if commit is None else
           f"git {commit}{' (tree modified)' if record['git_tree_modified'] else ''}")
    arguments = ", ".join(f"{name} = {json.dumps(value)}" for name, value in record["arguments"].items())
    return [
        f"- made by: `{record['made_by']}`, rollover-sweeper {record['package_version']}, {git}, "
        f"{record['created_utc']}",
        f"- model: {record['model_variant']}, integrator {record['integrator']}, dt {record['dt_s']:g} s, "
        f"overturn at |roll| > {record['overturn_roll_deg']:g} deg, kernel sources "
        f"{record['kernel_sources_digest'][:12]}; vehicle defaults: the variant's (in the Parquet footers)",
        f"- arguments: {arguments}",
        f"- libraries: {versions}",
    ]
