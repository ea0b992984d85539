"""The benchmarks' quick modes run end to end, so they never rot (figures are not checked)."""

import json
import subprocess
import sys
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]


def test_rollouts_per_second_quick_mode_writes_its_figures(tmp_path):
    out = tmp_path / "rps.json"
    done = subprocess.run([sys.executable, str(REPO / "benchmarks" / "rollouts_per_second.py"),
                           "--quick", "--json", str(out)], capture_output=True, text=True,
                          timeout=600)
    assert done.returncode == 0, done.stderr
    assert "x the NumPy reference on 1 core" in done.stdout
    figures = json.loads(out.read_text())
    assert figures["quick"] is True
    assert [row["batch"] for row in figures["rows"]] == [1, 16, 256]
    for row in figures["rows"]:
        assert row["rollouts_per_s_1t"] > 0 and row["rollouts_per_s_2t"] > 0
    assert figures["numpy_reference_s_per_rollout"] > 0
    assert figures["kernel_over_numpy_reference"] > 1
    assert figures["kernel_over_numpy_reference_per_core"] > 1
    assert 0 < figures["early_exit"]["steps_fraction"] < 1
    assert figures["machine"]["cpu_count"] >= 1
    assert figures["physical_cost"]["ratio"] > 0 and figures["variants"][1]["model"] == "physical"


def test_sweep_memory_quick_mode_runs():
    done = subprocess.run([sys.executable, str(REPO / "benchmarks" / "sweep_memory.py"), "--quick"],
                          capture_output=True, text=True, timeout=600)
    assert done.returncode == 0, done.stderr
    assert "rollouts" in done.stdout
