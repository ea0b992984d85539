"""Kill and resume: a real `sweeper run` process killed with SIGKILL mid-run, twice, then resumed."""

import subprocess
import sys
import time
from pathlib import Path

import pandas as pd
from sweep_support import assert_bit_identical

from sweeper import load_results, read_spec, sweep_table

REPO = Path(__file__).resolve().parents[1]

# 1600 rollouts of a 2 s plan in 100 chunks: a few seconds, so a kill lands mid-run
SPEC = """
[sweep]
name = "kill-and-resume"
chunk_size = 16

[[plans]]
name = "cut"
times_s = [0.0, 0.5, 1.0, 2.0]
left = [0.0, 1.0, 1.0, 1.0]
right = [0.0, 1.0, 0.3, 0.3]

[grid]
maneuver = ["cut"]
peak_throttle = [0.70, 0.72, 0.74, 0.76, 0.78, 0.80, 0.82, 0.84, 0.86, 0.88,
                 0.90, 0.92, 0.94, 0.96, 0.98, 1.00, 1.02, 1.04, 1.06, 1.08]
tire_stiffness_lbf_per_in = [10.0, 12.0, 14.0, 16.0, 18.0, 20.0, 22.0, 24.0, 26.0, 28.0]
cg_height_above_axle_in = [8.0, 10.0, 12.0, 14.0]
chassis_mass_lbm = [55.0, 60.0]
"""
N_CHUNKS = 100


def start_run(spec, out, jobs):
    return subprocess.Popen(
        [sys.executable, "-m", "sweeper.cli", "run", str(spec), "--out", str(out), "--jobs", str(jobs),
         "--quiet"], cwd=REPO, stdout=subprocess.PIPE, stderr=subprocess.PIPE, start_new_session=True)


def parts(out):
    return sorted(p.name for p in out.glob("part-*.parquet")) if out.is_dir() else []


def kill_when(process, ready, timeout_s=120.0):
    """SIGKILL ``process`` as soon as ``ready()`` holds; fail if it ends first."""
    deadline = time.monotonic() + timeout_s
    while not ready():
        assert process.poll() is None, f"the sweep ended before it could be killed: {process.stderr.read()}"
        assert time.monotonic() < deadline, "no progress to kill"
        time.sleep(0.002)
    process.kill()
    process.wait()
    assert process.returncode == -9


def temporary_files(out):
    return [p.name for p in out.glob(".part-*")] if out.is_dir() else []


def test_killed_twice_then_resumed_gives_the_uninterrupted_table(tmp_path):
    spec = tmp_path / "spec.toml"
    spec.write_text(SPEC)
    out = tmp_path / "results"

    first = start_run(spec, out, jobs=1)
    kill_when(first, lambda: len(parts(out)) >= 3)
    after_first = parts(out)
    assert 3 <= len(after_first) < N_CHUNKS

    # the second kill aims at a part being written (a temporary file), or a few parts later
    second = start_run(spec, out, jobs=1)
    kill_when(second, lambda: temporary_files(out) or len(parts(out)) >= len(after_first) + 5)
    after_second = parts(out)
    assert set(after_first) <= set(after_second) and len(after_second) < N_CHUNKS
    kept = {name: (out / name).stat().st_ino for name in after_second}

    third = start_run(spec, out, jobs=2)
    _, stderr = third.communicate(timeout=300)
    assert third.returncode == 0, stderr.decode()
    assert stderr == b""
    assert temporary_files(out) == []
    assert {name: (out / name).stat().st_ino for name in after_second} == kept, "done parts were redone"

    resumed, metadata = load_results(out)
    assert resumed["rollout_id"].is_unique and len(resumed) == metadata["n_rollouts"] == 1600
    uninterrupted = sweep_table(read_spec(spec), n_jobs=1)
    assert_bit_identical(resumed, uninterrupted)
    assert_bit_identical(pd.read_parquet(out), uninterrupted)
    assert len(parts(out)) == N_CHUNKS


def run_to_end(spec, out, jobs):
    process = start_run(spec, out, jobs)
    _, stderr = process.communicate(timeout=300)
    assert process.returncode == 0, stderr.decode()


def test_a_finished_sweep_run_again_computes_nothing(tmp_path):
    spec = tmp_path / "spec.toml"
    spec.write_text(SPEC.replace("chunk_size = 16", "chunk_size = 400")
                    .replace("chassis_mass_lbm = [55.0, 60.0]", "chassis_mass_lbm = [60.0]"))
    out = tmp_path / "results"
    run_to_end(spec, out, jobs=1)
    stamps = {name: (out / name).stat().st_mtime_ns for name in parts(out)}
    assert len(stamps) == 2
    run_to_end(spec, out, jobs=1)
    assert {name: (out / name).stat().st_mtime_ns for name in parts(out)} == stamps
