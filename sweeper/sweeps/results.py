"""The fixed column schema of sweep results, and building result tables from kernel output.

Columns, whatever is swept: ``rollout_id``, ``maneuver``, ``peak_throttle``,
``exit_at``, ``model``, ``integrator``, ``dt_s``, then every kernel parameter's resolved
value (the model variant's ``param_names``, unit-suffixed; an option as the position of
its choice), then the summary (``sweeper.SUMMARY_COLUMNS``). They are documented in
``docs/sweep_spec.md``. ``RESULT_COLUMNS`` and ``RESULT_SCHEMA`` are the default
(``thesis``) variant's; ``result_columns(model)`` and ``result_schema(model)`` any one's.
"""

import numpy as np
import pyarrow as pa
import pyarrow.parquet as pq

from kernels.layout import EXIT_MODES
from kernels.models import DEFAULT_MODEL, variant

from ..run.simulation import SUMMARY_COLUMNS, summary_frame

RUN_COLUMNS = ("rollout_id", "maneuver", "peak_throttle", "exit_at", "model", "integrator", "dt_s")
STRING_COLUMNS = ("maneuver", "exit_at", "model", "integrator", "status", "first_liftoff_tire",
                  "rest_position")


def input_columns(model=DEFAULT_MODEL):
    """The input columns of a results table of ``model``: the run's, then its parameters."""
    return RUN_COLUMNS + tuple(variant(model).param_names)


def result_columns(model=DEFAULT_MODEL):
    """Every column of a results table of ``model``, in order."""
    columns = input_columns(model) + tuple(SUMMARY_COLUMNS)
    if len(set(columns)) != len(columns):
        raise AssertionError(f"model {model!r}: input and summary column names collide")
    return columns


def result_schema(model=DEFAULT_MODEL):
    """The Arrow schema of a results table of ``model`` (without metadata)."""
    def arrow_type(name):
        if name == "rollout_id":
            return pa.int64()
        return pa.string() if name in STRING_COLUMNS else pa.float64()
    return pa.schema([pa.field(name, arrow_type(name), nullable=True) for name in result_columns(model)])


INPUT_COLUMNS = input_columns()
RESULT_COLUMNS = result_columns()
RESULT_SCHEMA = result_schema()


def results_table(first, packed, maneuver_code, maneuver_names, raw, dt_s):
    """One chunk's results as an Arrow table in RESULT_SCHEMA.

    Parameters
    ----------
    first : int
        rollout_id of the chunk's first rollout (ids are consecutive).
    packed : PackedBatch
        The chunk's kernel inputs.
    maneuver_code, maneuver_names : ndarray of int, tuple of str
        Each rollout's plan name as an index into ``maneuver_names``.
    raw : ndarray
        Kernel results, (n, len(variant.result_names)).
    dt_s : float
        Integrator step, s.
    """
    n = len(packed)
    schema = result_schema(packed.model)
    summary = summary_frame(raw, packed, dt_s)
    arrays = {
        "rollout_id": pa.array(np.arange(first, first + n, dtype=np.int64)),
        "maneuver": _names(maneuver_code, maneuver_names),
        "peak_throttle": pa.array(packed.peak, pa.float64()),
        "exit_at": _names(packed.exit_mode, EXIT_MODES),
        "model": pa.array([packed.model] * n, pa.string()),
        "integrator": pa.array([packed.integrator] * n, pa.string()),
        "dt_s": pa.array(np.full(n, float(dt_s)), pa.float64()),
    }
    for j, name in enumerate(variant(packed.model).param_names):
        arrays[name] = pa.array(np.ascontiguousarray(packed.params[:, j]), pa.float64())
    for name in SUMMARY_COLUMNS:
        kind = schema.field(name).type
        if kind == pa.string():
            # from_pandas: a missing value (None or NaN, by pandas version) becomes null
            arrays[name] = pa.array(summary[name].astype(object), pa.string(), from_pandas=True)
        else:
            arrays[name] = pa.array(summary[name].to_numpy(dtype=np.float64), pa.float64())
    return pa.Table.from_arrays([arrays[name] for name in schema.names], schema=schema)


def _names(codes, names):
    return pa.DictionaryArray.from_arrays(pa.array(np.asarray(codes, dtype=np.int32)),
                                          pa.array(list(names), pa.string())).cast(pa.string())


def _dictionary_encoded(name):
    """Whether a result column is written dictionary-encoded: the text columns and the
    inputs, which repeat across a sweep; not the summary floats, which rarely do (trying
    a dictionary on them costs more time than it saves space)."""
    return name in STRING_COLUMNS or (name not in SUMMARY_COLUMNS and name != "rollout_id")


METADATA_KEY = b"rollover_sweeper"
"""Key of the sweep's metadata (JSON) in a part's Parquet schema metadata."""


def encode_part(table, metadata_json):
    """A results table as the bytes of a Parquet file carrying the sweep's metadata JSON."""
    sink = pa.BufferOutputStream()
    dictionary = [name for name in table.column_names if _dictionary_encoded(name)]
    pq.write_table(table.replace_schema_metadata({METADATA_KEY: metadata_json}), sink,
                   compression="zstd", write_page_checksum=True, use_dictionary=dictionary)
    return sink.getvalue().to_pybytes()


def decode_part(data):
    """The results table (without metadata) held by the bytes of a Parquet part."""
    return pq.read_table(pa.BufferReader(data)).replace_schema_metadata(None)


def results_frame(table):
    """An Arrow results table as the pandas DataFrame users get (index 0..n-1)."""
    return table.replace_schema_metadata(None).to_pandas()
