"""Faults of a running sweep: Ctrl-C, a kill -9 of the parent, Dask workers killed (one, or all)."""

import os
import re
import signal
import subprocess
import sys
import threading
import time
from pathlib import Path

import psutil
import pytest
from sweep_support import SMALL_GRID, SMALL_SETTINGS, assert_bit_identical
from test_resume import SPEC, parts, start_run, temporary_files

import sweeper.run.parallel as parallel_module
import sweeper.sweeps.sweeping as sweep_module
from sweeper import load_results, sweep
from sweeper.cli import main as cli_main
from sweeper.sweeps.chunks import compute_chunk

TESTS = Path(__file__).resolve().parent


def wait_for(condition, timeout_s, what):
    deadline = time.monotonic() + timeout_s
    while not condition():
        assert time.monotonic() < deadline, f"timed out waiting for {what}"
        time.sleep(0.01)


def alive(process):
    try:
        return process.is_running() and process.status() != psutil.STATUS_ZOMBIE
    except psutil.NoSuchProcess:
        return False


LONG_SPEC = SPEC.replace("chassis_mass_lbm = [55.0, 60.0]",
                        "chassis_mass_lbm = [50.0, 52.5, 55.0, 57.5, 60.0, 62.5, 65.0, 67.5]")
"""SPEC with 4x the rollouts (6,400, 400 parts): the sweep must outlive the 3-part mark by
far more than a loaded machine's scheduling delays."""
assert LONG_SPEC != SPEC


def test_ctrl_c_stops_with_one_line_and_status_130_keeping_parts(tmp_path):
    spec = tmp_path / "spec.toml"
    spec.write_text(LONG_SPEC)
    out = tmp_path / "results"
    process = start_run(spec, out, jobs=2)
    wait_for(lambda: len(parts(out)) >= 3 or process.poll() is not None, 120, "three parts")
    assert process.poll() is None, "the sweep ended before Ctrl-C"
    # the terminal sends Ctrl-C's SIGINT to the whole foreground group: parent and workers
    os.killpg(process.pid, signal.SIGINT)
    _, stderr = process.communicate(timeout=30)
    assert process.returncode == 130
    assert stderr.decode().splitlines() == [
        f"sweeper: interrupted; completed chunks are in {out}; run the same command again to resume"]
    kept = {name: (out / name).stat().st_ino for name in parts(out)}
    assert len(kept) >= 3 and temporary_files(out) == []
    resumed = start_run(spec, out, jobs=2)
    _, stderr = resumed.communicate(timeout=120)
    assert resumed.returncode == 0, stderr.decode()
    assert {name: (out / name).stat().st_ino for name in kept} == kept
    assert len(load_results(out)[0]) == 6400


def test_workers_exit_when_their_parent_is_killed(tmp_path):
    spec = tmp_path / "spec.toml"
    spec.write_text(SPEC)
    out = tmp_path / "results"
    process = start_run(spec, out, jobs=2)
    wait_for(lambda: len(parts(out)) >= 2 or process.poll() is not None, 120, "two parts")
    children = psutil.Process(process.pid).children(recursive=True)
    workers = [child for child in children if any("LokyProcess" in word for word in child.cmdline())]
    assert len(workers) == 2, [child.cmdline() for child in children]
    process.kill()  # the parent alone: its workers are not signalled
    process.wait()
    try:
        wait_for(lambda: not any(alive(child) for child in children), 10, "the workers to exit")
    finally:
        for child in children:
            if alive(child):
                child.kill()


def slow_compute(task):
    """compute_chunk, a quarter second slower: a Dask sweep of a few chunks lasts long enough to
    kill its workers in the middle."""
    time.sleep(0.25)
    return compute_chunk(task)


@pytest.fixture(scope="module")
def scheduler():
    distributed = pytest.importorskip("distributed")
    with distributed.LocalCluster(n_workers=0, host="127.0.0.1", dashboard_address=None) as cluster, \
            distributed.Client(cluster.scheduler_address, set_as_default=False) as client:
        yield cluster.scheduler_address, client


class Workers:
    """Dask worker processes without a nanny (so a SIGKILL is final), started for one test."""

    def __init__(self, scheduler):
        self.address, self.client = scheduler
        self.processes = []

    def start(self, n):
        known = len(self.client.nthreads())
        environment = {**os.environ, "PYTHONPATH": os.pathsep.join([str(TESTS), os.environ.get("PYTHONPATH", "")])}
        for _ in range(n):
            self.processes.append(subprocess.Popen(
                [sys.executable, "-m", "distributed.cli.dask_worker", self.address, "--nthreads", "1",
                 "--no-nanny", "--host", "127.0.0.1", "--no-dashboard"], env=environment,
                stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL))
        wait_for(lambda: len(self.client.nthreads()) == known + n, 60, f"{n} Dask workers")

    def kill(self, processes):
        for process in processes:
            process.kill()
            process.wait()

    def stop(self):
        self.kill([process for process in self.processes if process.poll() is None])


@pytest.fixture
def workers(scheduler):
    started = Workers(scheduler)
    yield started
    started.stop()
    wait_for(lambda: not started.client.nthreads(), 30, "the workers to leave")


@pytest.fixture(scope="module")
def reference():
    return sweep(grid=SMALL_GRID, n_jobs=1, **SMALL_SETTINGS)


def small_spec(tmp_path):
    spec = tmp_path / "spec.toml"
    spec.write_text(
        '[sweep]\nexit_at = "liftoff"\nchunk_size = 2\n'
        '[[plans]]\nname = "short_cut"\ntimes_s = [0.0, 0.15, 0.3]\nleft = [0.0, 1.0, 1.0]\nright = [0.0, 1.0, 0.2]\n'
        '[grid]\nmaneuver = ["short_cut", "jturn_mirrored"]\npeak_throttle = [0.8, 1.0, 1.2]\n'
        'cg_height_above_axle_in = [8.0, 12.0]\ntire_stiffness_lbf_per_in = [10.0, 20.0, 30.0]\n')
    return spec


def run_while(action, argv, timeout_s=60):
    """cli_main(argv) in a thread while ``action()`` runs here; (exit status, seconds from the end of
    the action to the end of the run). Fails, rather than hangs, if the run does not end."""
    result = {}
    thread = threading.Thread(target=lambda: result.setdefault("status", cli_main(argv)), daemon=True)
    thread.start()
    action()
    acted = time.monotonic()
    thread.join(timeout_s)
    assert not thread.is_alive(), f"the sweep did not end within {timeout_s} s"
    return result["status"], time.monotonic() - acted


def test_one_dask_worker_killed_the_other_finishes_the_sweep(workers, reference, tmp_path, monkeypatch):
    monkeypatch.setattr(sweep_module, "compute_chunk", slow_compute)
    workers.start(2)
    out = tmp_path / "results"
    status, _ = run_while(
        lambda: (wait_for(lambda: len(parts(out)) >= 2, 60, "two parts"), workers.kill(workers.processes[:1])),
        ["run", str(small_spec(tmp_path)), "--out", str(out), "--backend", "dask", "--scheduler",
         workers.address, "--quiet"])
    assert status == 0
    assert_bit_identical(load_results(out)[0], reference)


def test_every_dask_worker_killed_ends_the_run_with_one_line_then_it_resumes(
        workers, reference, tmp_path, monkeypatch, capsys):
    monkeypatch.setattr(sweep_module, "compute_chunk", slow_compute)
    monkeypatch.setattr(parallel_module, "DASK_NO_WORKERS_GRACE_S", 2.0)
    workers.start(2)
    out = tmp_path / "results"
    spec = small_spec(tmp_path)
    argv = ["run", str(spec), "--out", str(out), "--backend", "dask", "--scheduler", workers.address, "--quiet"]
    status, after_kill_s = run_while(
        lambda: (wait_for(lambda: len(parts(out)) >= 2, 60, "two parts"), workers.kill(workers.processes)), argv)
    assert status == 1 and after_kill_s < 2.0 + 10
    lines = capsys.readouterr().err.splitlines()
    assert len(lines) == 1, lines
    assert re.match(rf"sweeper: error: the Dask cluster at {workers.address} has had no workers for [23] s, "
                    rf"with the chunks of rollouts [0-9., ]+ unfinished", lines[0]), lines[0]
    assert lines[0].endswith(f"completed chunks are in {out}; run again to resume")
    kept = {name: (out / name).stat().st_ino for name in parts(out)}
    assert 2 <= len(kept) < 18
    monkeypatch.undo()
    workers.start(1)
    assert cli_main(argv) == 0
    assert {name: (out / name).stat().st_ino for name in kept} == kept
    assert_bit_identical(load_results(out)[0], reference)
