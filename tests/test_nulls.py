"""Missing values: one convention per type, in every table the sweeps and simulations give.

Numbers: NaN (in pandas and in Parquet, never a Parquet null). Text: a Parquet null,
read by pandas into its ``str`` dtype, whose missing value is NaN (``pd.isna`` true);
never the text "nan", "None" or "<NA>", and never a nullable ``<NA>`` dtype.
"""

import numpy as np
import pandas as pd
import pyarrow as pa
import pyarrow.parquet as pq
import pytest
from sweep_support import SHORT_CUT

from sweeper import RESULT_COLUMNS, Rollout, load_results, run_sweep, simulate, sweep_spec, sweep_table, trajectory
from sweeper.sweeps.results import STRING_COLUMNS

# "finished" rows (no lift-off: tire and times missing) next to "lifted" ones
GRID = {"maneuver": [SHORT_CUT], "peak_throttle": [0.3, 1.2], "cg_height_above_axle_in": [8.0, 14.0]}
NOT_TEXT = {"nan", "NaN", "None", "<NA>", ""}


@pytest.fixture(scope="module")
def folder(tmp_path_factory):
    out = tmp_path_factory.mktemp("nulls") / "results"
    run_sweep(sweep_spec(grid=GRID, exit_at="liftoff"), out, n_jobs=1)
    return out


def assert_frame_convention(frame):
    assert frame["first_liftoff_tire"].isna().any() and frame["first_liftoff_tire"].notna().any()
    for name in frame.columns:
        column = frame[name]
        if name in STRING_COLUMNS:
            assert column.dtype == "str", name
            assert all(value is np.nan for value in column[column.isna()]), name
            assert not set(column.dropna()) & NOT_TEXT, name
        elif name == "rollout_id":
            assert column.dtype == np.int64
        else:
            assert column.dtype == np.float64, (name, column.dtype)
    missing = frame["first_liftoff_tire"].isna()
    assert frame.loc[missing, "first_liftoff_time_s"].isna().all()
    assert frame.loc[~missing, "first_liftoff_time_s"].notna().all()


def test_results_tables_use_nan_for_numbers_and_a_missing_str_for_text(folder):
    assert_frame_convention(load_results(folder)[0])
    assert_frame_convention(pd.read_parquet(folder))
    assert_frame_convention(sweep_table(sweep_spec(grid=GRID, exit_at="liftoff"), n_jobs=1))
    assert_frame_convention(simulate([Rollout(SHORT_CUT, peak, exit_at="liftoff") for peak in (0.3, 1.2)]))


def test_parts_store_nan_for_numbers_and_null_for_text(folder):
    table = pa.concat_tables([pq.read_table(part) for part in sorted(folder.glob("part-*.parquet"))])
    assert table.column_names == list(RESULT_COLUMNS)
    for name in table.column_names:
        column = table.column(name)
        if name in STRING_COLUMNS:
            assert not set(column.drop_null().to_pylist()) & NOT_TEXT, name
        else:
            assert column.null_count == 0, name
    assert table.column("first_liftoff_tire").null_count > 0
    assert np.isnan(table.column("first_liftoff_time_s").to_numpy()).any()


def test_a_trajectory_is_numbers_only_and_its_summary_follows_the_convention(tmp_path):
    frame = trajectory(Rollout(SHORT_CUT, 0.3), every=50)
    assert (frame.dtypes == np.float64).all()
    summary = frame.attrs["summary"]
    assert summary["first_liftoff_tire"] is np.nan and np.isnan(summary["first_liftoff_time_s"])
    frame.to_parquet(tmp_path / "t.parquet")
    assert all(column.null_count == 0 for column in pq.read_table(tmp_path / "t.parquet").columns)
