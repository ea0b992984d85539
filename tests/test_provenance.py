"""Every output says what made it: provenance in Parquet footers and report headers, sweeper --version."""

import subprocess
import sys

import pandas as pd
import pytest

from sweeper.cli import main as sweeper_main
from sweeper.sweeps.provenance import markdown_header, provenance, read_provenance, write_parquet
from sweeper.sweeps.storage import _git_commit


def test_provenance_round_trips_through_a_parquet_footer(tmp_path):
    record = provenance("tests", {"peak_throttle": 0.9}, integrator="rk4", dt_s=0.0005)
    path = write_parquet(pd.DataFrame({"x_in": [1.0, 2.0]}), tmp_path / "t.parquet", record)
    assert read_provenance(path) == record
    assert pd.read_parquet(path)["x_in"].tolist() == [1.0, 2.0]
    assert record["integrator"] == "rk4" and record["dt_s"] == 0.0005 and record["model_variant"] == "thesis"
    assert record["git_commit"] == _git_commit()
    assert read_provenance(write_parquet(pd.DataFrame({"a": [1]}), tmp_path / "u.parquet", {})) == {}
    pd.DataFrame({"a": [1]}).to_parquet(tmp_path / "plain.parquet")
    assert read_provenance(tmp_path / "plain.parquet") is None


def test_markdown_header_names_the_model_and_the_arguments():
    lines = markdown_header(provenance("studies.x", {"settle_s": 2.0}))
    text = "\n".join(lines)
    assert text.startswith("- made by: `studies.x`, rollover-sweeper ")
    assert "integrator euler, dt 0.001 s" in text and "settle_s = 2.0" in text and "numba " in text


def test_sweeper_version(capsys):
    with pytest.raises(SystemExit) as exit_info:
        sweeper_main(["--version"])
    assert exit_info.value.code == 0
    out = capsys.readouterr().out
    assert out.startswith("rollover-sweeper 0.1.0") and out.count("\n") == 1
    commit = _git_commit()
    if commit:
        assert f"git {commit[:12]}" in out
    done = subprocess.run([sys.executable, "-m", "sweeper.cli", "--version"], capture_output=True, text=True)
    assert done.returncode == 0 and done.stdout.startswith("rollover-sweeper ")


def test_trajectory_files_carry_their_provenance(tmp_path):
    from sweeper.cli import main

    target = tmp_path / "jturn.parquet"
    assert main(["simulate", "--maneuver", "jturn", "--peak-throttle", "0.5", "--integrator", "rk4",
                 "--trajectory", str(target), "--every", "100"]) == 0
    record = read_provenance(target)
    assert record["made_by"] == "sweeper simulate"
    assert record["integrator"] == "rk4" and record["model_variant"] == "thesis"
    assert record["arguments"]["peak_throttle"] == 0.5 and record["dt_s"] == 0.001
    assert record["git_commit"] is None or len(record["git_commit"]) == 40
