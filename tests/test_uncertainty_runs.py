"""Uncertainty runs: bit-identical across jobs, chunk sizes and Dask; kill -9 then resume."""

import dataclasses
import subprocess
import sys
import time
from pathlib import Path

import pytest
from sweep_support import assert_bit_identical

from sweeper.cli import main as cli_main
from sweeper.uncertainty import load_samples, read_uncertainty_spec, uncertainty_samples, uncertainty_spec

REPO = Path(__file__).resolve().parents[1]

PARAMETERS = {
    "cg_height_above_axle_in": {"distribution": "normal", "mean": 10.0, "sd": 1.5, "low": 6.0, "high": 14.0},
    "tire_stiffness_lbf_per_in": {"distribution": "triangular", "low": 8.0, "mode": 10.0, "high": 14.0},
    "tire_adhesion_coeff": {"distribution": "discrete", "values": [0.6, 0.8], "weights": [0.25, 0.75]},
}


@pytest.fixture(scope="module")
def reference():
    spec = uncertainty_spec(PARAMETERS, samples=24, seed=11, events=("liftoff", "overturn"), chunk_size=24)
    return spec, uncertainty_samples(spec, n_jobs=1)[0]


@pytest.mark.parametrize("jobs, chunk", [(2, 8), (1, 5), (2, 7)])
def test_same_seed_same_table_whatever_the_jobs_and_chunks(reference, jobs, chunk):
    spec, table = reference
    assert len(table) == 24 and table["liftoff_outcome"].eq("found").any()
    again, _ = uncertainty_samples(dataclasses.replace(spec, chunk_size=chunk), n_jobs=jobs)
    assert_bit_identical(again, table)


def test_dask_local_cluster_gives_the_same_table_into_a_folder(reference, tmp_path):
    distributed = pytest.importorskip("distributed")
    spec, table = reference
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True, host="127.0.0.1",
                                  dashboard_address=None) as cluster:
        from sweeper.uncertainty import run_uncertainty

        run_uncertainty(dataclasses.replace(spec, chunk_size=6), tmp_path / "dask", backend="dask",
                        scheduler=cluster.scheduler_address, figures=False)
    assert_bit_identical(load_samples(tmp_path / "dask")[0], table)


SPEC = """
[uncertainty]
name = "kill-and-resume"
samples = 96
seed = 4
events = ["liftoff"]
chunk_size = 4
speeds_rpm = [450.0]

[parameters.cg_height_above_axle_in]
distribution = "normal"
mean = 10.0
sd = 1.5
low = 6.0
high = 14.0

[parameters.chassis_mass_lbm]
distribution = "uniform"
low = 55.0
high = 65.0
"""


def start(spec, out):
    return subprocess.Popen([sys.executable, "-m", "sweeper.cli", "uncertainty", str(spec), "--out", str(out),
                             "--jobs", "1", "--quiet", "--no-figures"], cwd=REPO, stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, start_new_session=True)


def parts(out):
    folder = out / "samples"
    return sorted(p.name for p in folder.glob("part-*.parquet")) if folder.is_dir() else []


def test_killed_mid_run_then_resumed_gives_the_uninterrupted_table(tmp_path):
    spec = tmp_path / "spec.toml"
    spec.write_text(SPEC)
    out = tmp_path / "study"
    process = start(spec, out)
    deadline = time.monotonic() + 120
    while len(parts(out)) < 3:
        assert process.poll() is None, process.stderr.read().decode()
        assert time.monotonic() < deadline, "no progress to kill"
        time.sleep(0.005)
    process.kill()
    process.wait()
    assert process.returncode == -9
    done = parts(out)
    assert 3 <= len(done) < 24
    kept = {name: (out / "samples" / name).stat().st_ino for name in done}

    assert cli_main(["uncertainty", str(spec), "--out", str(out), "--jobs", "2", "--quiet", "--no-figures"]) == 0
    assert {name: (out / "samples" / name).stat().st_ino for name in done} == kept, "done parts were redone"
    assert len(parts(out)) == 24
    resumed, metadata = load_samples(out)
    assert metadata["n_samples"] == 96 and resumed["sample_id"].is_unique
    uninterrupted, _ = uncertainty_samples(read_uncertainty_spec(spec), n_jobs=1)
    assert_bit_identical(resumed, uninterrupted)
    assert (out / "probabilities.parquet").is_file() and (out / "summary.md").is_file()


def test_corrupted_bytes_inside_a_samples_part_are_found_refused_and_redone(reference, tmp_path):
    from test_storage import flip_bytes

    from sweeper.sweeps.storage import SweepFolderError
    from sweeper.uncertainty import run_uncertainty
    from sweeper.uncertainty.running import prepare
    from sweeper.uncertainty.storage import scan_samples, study_metadata

    spec, table = reference
    spec = dataclasses.replace(spec, chunk_size=8)
    out = tmp_path / "study"
    run_uncertainty(spec, out, n_jobs=1, progress=False, figures=False)
    names = sorted(p.name for p in (out / "samples").glob("part-*.parquet"))
    assert len(names) == 3 and len((out / "samples" / "_parts.sha256").read_text().splitlines()) == 3
    flip_bytes(out / "samples" / names[1])
    response, design = prepare(spec)
    scan = scan_samples(out / "samples", study_metadata(spec, design, response), response.schema(spec))
    assert [(p.path.name, p.problem.split(" (")[0]) for p in scan.damaged] == [
        (names[1], "its bytes differ from the SHA-256 recorded when it was written")]
    with pytest.raises(SweepFolderError, match=rf"{names[1]}: its bytes differ from the SHA-256 .* run the same"):
        load_samples(out)
    untouched = {name: (out / "samples" / name).stat().st_ino for name in (names[0], names[2])}
    report = run_uncertainty(spec, out, n_jobs=1, progress=False, figures=False)
    assert report.damaged_parts == (names[1],) and (report.n_reused, report.n_computed) == (16, 8)
    assert {name: (out / "samples" / name).stat().st_ino for name in untouched} == untouched
    assert_bit_identical(load_samples(out)[0], table)
    assert len((out / "samples" / "_parts.sha256").read_text().splitlines()) == 3
