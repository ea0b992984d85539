"""Command-line errors and warnings: one line each, exit status 2 for errors, nothing half-written."""

import re
import subprocess
import sys
import time
from pathlib import Path

import pytest
from sweep_support import SMALL_GRID, SMALL_SETTINGS

import sweeper.sweeps.sweeping as sweep_module
from sweeper import run_sweep, sweep_spec
from sweeper.cli import main as cli_main
from sweeper.sweeps.spec import InputWarning

REPO = Path(__file__).resolve().parents[1]

SHORT_SPEC = """
[sweep]
name = "short"
[[plans]]
name = "short_cut"
times_s = [0.0, 0.15, 0.3]
left = [0.0, 1.0, 1.0]
right = [0.0, 1.0, 0.2]
"""


def error_line(capsys):
    """The one line a failed command printed on stderr."""
    captured = capsys.readouterr()
    lines = captured.err.splitlines()
    assert len(lines) == 1, captured.err
    return lines[0]


def sweeper_process(*args, **options):
    return subprocess.run([sys.executable, "-m", "sweeper.cli", *args], cwd=REPO, capture_output=True,
                          timeout=60, **options)


@pytest.mark.parametrize("where, message", [
    ("missing/history.parquet", r"--trajectory .*missing/history\.parquet: the folder .*missing does not exist"),
    ("a_folder", r"--trajectory .*a_folder: is a folder; give a file name, e\.g\. .*a_folder/trajectory\.parquet"),
    ("a_file/history.parquet", r"the folder .*a_file is not a folder"),
])
def test_trajectory_into_a_missing_folder_or_onto_a_folder(tmp_path, capsys, where, message):
    (tmp_path / "a_folder").mkdir()
    (tmp_path / "a_folder" / "kept.txt").write_text("mine")
    (tmp_path / "a_file").write_text("mine")
    before = sorted(p.relative_to(tmp_path) for p in tmp_path.rglob("*"))
    status = cli_main(["simulate", "--maneuver", "straight", "--peak-throttle", "0.5",
                       "--trajectory", str(tmp_path / where)])
    assert status == 2
    assert re.search(message, error_line(capsys))
    assert sorted(p.relative_to(tmp_path) for p in tmp_path.rglob("*")) == before


def test_trajectory_file_is_written_whole_under_its_name(tmp_path, capsys):
    target = tmp_path / "history.parquet"
    assert cli_main(["simulate", "--maneuver", "straight", "--peak-throttle", "0.5", "--every", "100",
                     "--trajectory", str(target)]) == 0
    assert [p.name for p in tmp_path.iterdir()] == ["history.parquet"]
    assert f"trajectory: {target}" in capsys.readouterr().out


@pytest.fixture(scope="module")
def folder(tmp_path_factory):
    out = tmp_path_factory.mktemp("info") / "results"
    run_sweep(sweep_spec(grid=SMALL_GRID, chunk_size=16, **SMALL_SETTINGS), out, n_jobs=1)
    return out


@pytest.mark.parametrize("json", [False, True])
def test_info_into_a_closed_pipe_is_one_line_not_a_traceback(folder, json):
    # `sweeper info DIR | head`: the reader has gone before the output is written
    process = subprocess.Popen([sys.executable, "-m", "sweeper.cli", "info", str(folder)] + ["--json"] * json,
                               cwd=REPO, stdout=subprocess.PIPE, stderr=subprocess.PIPE)
    process.stdout.close()
    stderr = process.stderr.read().decode()
    assert process.wait(timeout=60) == 2
    assert stderr.splitlines() == ["sweeper: error: the output was closed before it was all written (broken pipe)"]


def test_a_scheduler_that_is_no_address_is_one_line_and_no_hang(tmp_path):
    pytest.importorskip("distributed")
    spec = tmp_path / "spec.toml"
    spec.write_text(SHORT_SPEC + '[grid]\nmaneuver = ["short_cut"]\npeak_throttle = [0.9]\n')
    started = time.monotonic()
    done = sweeper_process("run", str(spec), "--out", str(tmp_path / "out"), "--backend", "dask",
                           "--scheduler", "nonsense")
    assert time.monotonic() - started < 20
    assert done.returncode == 2
    assert done.stderr.decode().splitlines() == [
        "sweeper: error: scheduler 'nonsense' is not a Dask scheduler address (missing port number in address "
        "'nonsense'); e.g. tcp://10.0.0.5:8786"]
    assert not (tmp_path / "out").exists()


def run_spec(tmp_path, text, out="out"):
    spec = tmp_path / "spec.toml"
    spec.write_text(SHORT_SPEC + text)
    return cli_main(["run", str(spec), "--out", str(tmp_path / out), "--quiet"])


def test_the_same_explicit_rollout_twice_is_refused_naming_both_rows(tmp_path, capsys):
    (tmp_path / "rows.csv").write_text("maneuver,peak_throttle,tire_stiffness_lbf_per_in\n"
                                       "short_cut,1.0,20\nshort_cut,0.9,20\n")
    status = run_spec(tmp_path, '[rollouts]\ncsv = "rows.csv"\nrows = [\n'
                                '  { maneuver = "short_cut", peak_throttle = 0.8 },\n'
                                '  { maneuver = "short_cut", peak_throttle = 0.9, tire_stiffness_lbf_per_in = 20.0 },\n'
                                ']\n')
    assert status == 2
    assert error_line(capsys) == (
        "sweeper: error: row 1 of rows.csv (line 3) and [rollouts] rows entry 1 are "
        "the same rollout (same maneuver, exit mode, peak throttle and parameters); give each rollout once")
    assert not (tmp_path / "out").exists()


def test_rollouts_that_differ_in_exit_mode_are_not_duplicates(tmp_path):
    assert run_spec(tmp_path, '[rollouts]\nrows = [\n  { maneuver = "short_cut", peak_throttle = 0.8 },\n'
                              '  { maneuver = "short_cut", peak_throttle = 0.8, exit_at = "liftoff" },\n]\n') == 0


@pytest.mark.parametrize("text, message", [
    ('[grid]\nmaneuver = ["short_cut"]\npeak_throttle = [0.9, -1.0]\n',
     "grid axis 'peak_throttle', entry 1: peak_throttle must be >= 0 (reverse driving is not offered), got -1"),
    ('[rollouts]\nrows = [{ maneuver = "short_cut", peak_throttle = -0.5 }]\n',
     "[rollouts] rows entry 0, column 'peak_throttle': peak_throttle must be >= 0 (reverse driving is not "
     "offered), got -0.5"),
])
def test_a_negative_peak_throttle_is_refused_naming_the_field(tmp_path, capsys, text, message):
    assert run_spec(tmp_path, text) == 2
    assert error_line(capsys) == f"sweeper: error: {message}"
    assert not (tmp_path / "out").exists()


def test_a_peak_throttle_above_two_is_run_with_one_warning_line(tmp_path, capsys):
    assert run_spec(tmp_path, '[grid]\nmaneuver = ["short_cut"]\npeak_throttle = [0.9, 2.5, 50.0]\n') == 0
    assert error_line(capsys) == (
        "sweeper: warning: grid axis 'peak_throttle', entry 2: peak_throttle 50 (and 1 more above it) is above 2, "
        "over twice the motor's rated voltage (the thesis drives 0.83-1.06); running it anyway")
    assert run_spec(tmp_path, '[grid]\nmaneuver = ["short_cut"]\npeak_throttle = [0.0, 2.0]\n', "other") == 0
    assert capsys.readouterr().err == ""
    with pytest.warns(InputWarning, match="entry 0: peak_throttle 3 is above 2"):
        run_sweep(sweep_spec(grid={"maneuver": ["jturn"], "peak_throttle": [3.0]}, exit_at="liftoff"),
                  tmp_path / "api", n_jobs=1)


def test_simulate_checks_the_peak_throttle_too(capsys):
    assert cli_main(["simulate", "--maneuver", "straight", "--peak-throttle", "-1"]) == 2
    assert error_line(capsys) == ("sweeper: error: --peak-throttle: peak_throttle must be >= 0 (reverse "
                                  "driving is not offered), got -1")


def test_a_sweep_of_more_than_a_million_rollouts_says_so_before_it_starts(tmp_path, monkeypatch, capsys):
    events = []
    monkeypatch.setattr(sweep_module, "warm_kernel", lambda *pair: events.append("started"))  # the first step of a run
    grid = {"maneuver": ["jturn"], "peak_throttle": [0.5 + k / 1000 for k in range(1000)],
            "tire_stiffness_lbf_per_in": [10.0 + k / 1000 for k in range(1001)]}
    spec = sweep_spec(grid=grid, name="big")

    def stop(*args, **kwargs):
        raise RuntimeError("stop here")

    with monkeypatch.context() as patch:
        patch.setattr(sweep_module, "SweepFolder", stop)
        with pytest.raises(RuntimeError, match="stop here"):
            run_sweep(spec, tmp_path / "big", n_jobs=1, notify=events.append)
    assert events == ["sweep 'big' has 1,001,000 rollouts; starting (Ctrl-C stops it, running it again resumes)",
                      "started"]
    # the command line prints it unless --quiet; a sweep of a million exactly does not
    monkeypatch.setattr(sweep_module, "LARGE_SWEEP_ROLLOUTS", 2)
    assert run_spec(tmp_path, '[grid]\nmaneuver = ["short_cut"]\npeak_throttle = [0.8, 0.9, 1.0]\n') == 0
    assert capsys.readouterr().err == ""
    spec_file = tmp_path / "spec.toml"
    assert cli_main(["run", str(spec_file), "--out", str(tmp_path / "again")]) == 0
    assert error_line(capsys) == ("sweeper: sweep 'short' has 3 rollouts; starting (Ctrl-C stops it, "
                                  "running it again resumes)")
    monkeypatch.setattr(sweep_module, "LARGE_SWEEP_ROLLOUTS", 3)
    assert cli_main(["run", str(spec_file), "--out", str(tmp_path / "third")]) == 0
    assert capsys.readouterr().err == ""
