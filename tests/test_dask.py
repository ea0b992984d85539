"""The Dask backend: a LocalCluster on loopback gives the table the local run gives, bit for bit."""

import pytest
from sweep_support import SMALL_GRID, SMALL_SETTINGS, assert_bit_identical

from sweeper import load_results, run_sweep, sweep, sweep_spec
from sweeper.cli import main as cli_main

distributed = pytest.importorskip("distributed")


@pytest.fixture(scope="module")
def cluster():
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True,
                                  host="127.0.0.1", dashboard_address=None) as local:
        yield local


@pytest.fixture(scope="module")
def loky_table():
    return sweep(grid=SMALL_GRID, n_jobs=2, chunk_size=8, **SMALL_SETTINGS)


def test_dask_cluster_gives_the_loky_table(cluster, loky_table):
    table = sweep(grid=SMALL_GRID, backend="dask", scheduler=cluster.scheduler_address, chunk_size=5,
                  **SMALL_SETTINGS)
    assert_bit_identical(table, loky_table)


def test_dask_run_into_a_folder_from_the_command_line(cluster, loky_table, tmp_path):
    spec = tmp_path / "spec.toml"
    spec.write_text(
        '[sweep]\nexit_at = "liftoff"\nchunk_size = 16\n'
        '[[plans]]\nname = "short_cut"\ntimes_s = [0.0, 0.15, 0.3]\nleft = [0.0, 1.0, 1.0]\nright = [0.0, 1.0, 0.2]\n'
        '[grid]\nmaneuver = ["short_cut", "jturn_mirrored"]\npeak_throttle = [0.8, 1.0, 1.2]\n'
        'cg_height_above_axle_in = [8.0, 12.0]\ntire_stiffness_lbf_per_in = [10.0, 20.0, 30.0]\n')
    out = tmp_path / "results"
    assert cli_main(["run", str(spec), "--out", str(out), "--backend", "dask",
                     "--scheduler", cluster.scheduler_address, "--quiet"]) == 0
    table, metadata = load_results(out)
    assert_bit_identical(table, loky_table)
    assert metadata["n_rollouts"] == 36


def test_dask_backend_needs_a_reachable_scheduler(tmp_path):
    spec = sweep_spec(grid=SMALL_GRID, **SMALL_SETTINGS)
    with pytest.raises(ValueError, match="needs a scheduler address"):
        run_sweep(spec, tmp_path / "a", backend="dask")
    with pytest.raises(ValueError, match="jobs applies to the loky backend"):
        run_sweep(spec, tmp_path / "b", backend="dask", scheduler="tcp://127.0.0.1:1", n_jobs=2)
    with pytest.raises(ValueError, match="needs the dask backend"):
        run_sweep(spec, tmp_path / "c", scheduler="tcp://127.0.0.1:1")
    assert not any((tmp_path / name).exists() for name in "abc")
