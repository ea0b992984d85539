"""Rollouts per second of the batch kernel, against baselines measured in the same run.

Work unit (issue 3): the thesis J-turn (plan02, 6 s at dt = 1 ms: 6001 Euler steps) on
the thesis vehicle, peak throttle spread over 0.8-1.0. Measured, in one run:

* the Numba batch kernel at batch sizes 1 .. 8192 on 1 and 2 threads;
* the plain NumPy reference stepper (kernels/reference.py) on the same work;
* cold compile time (a fresh process, an empty cache; the best of ``COLD_STARTS``, each
  from its own empty cache, all of them reported) and time to a first result in a
  second process with the cache warm;
* early exit: the same batch stopped at first lift-off against the full runs.

Prints a table and writes the figures, with the CPU model, core count, library
versions and the machine's load, as JSON. ``--quick`` is a small version CI runs so
the script never rots; its figures are not the ones to quote.

    python benchmarks/rollouts_per_second.py            # full run, a few minutes
    python benchmarks/rollouts_per_second.py --quick
"""

import argparse
import json
import math
import os
import platform
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

REPO = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO))

import llvmlite  # noqa: E402
import numba  # noqa: E402

from kernels.driver import steps_for  # noqa: E402
from kernels.integrators import INTEGRATORS  # noqa: E402
from kernels.models import VARIANTS  # noqa: E402
from kernels.reference import reference_rollout  # noqa: E402
from sweeper import Rollout, pack, plan_named, vehicle_parameters  # noqa: E402
from sweeper.model.terrain import Heightfield, Plank, Terrain  # noqa: E402
from sweeper.run.simulation import run_packed  # noqa: E402

DT_S = 0.001
PEAK_RANGE = (0.8, 1.0)
MANEUVER = "jturn"
COLD_STARTS = 3
"""Cold starts measured, each from its own empty cache: this project's shared VM moves a
single one by 10-20 % (9.8 and 11.0 s in two benchmark runs of the same build an hour
apart), so the best is the figure to quote, as for the kernel's timings."""
STEPS_PER_ROLLOUT = steps_for(plan_named(MANEUVER).duration_s, DT_S)

_FIRST_RESULT_SCRIPT = """
import time, sys
start = time.perf_counter()
sys.path.insert(0, {repo!r})
from sweeper import Rollout, simulate
simulate([Rollout("jturn", 0.9)])
print(time.perf_counter() - start)
"""


def work_unit(n, exit_at="never", model="thesis", integrator=None, terrain=None):
    peaks = np.linspace(*PEAK_RANGE, n) if n > 1 else np.array([0.9])
    return pack([Rollout(MANEUVER, float(p), exit_at=exit_at, model=model, integrator=integrator,
                         terrain=terrain)
                 for p in peaks], DT_S)


def terrains():
    """The terrains whose cost the benchmark states against flat ground, on the J-turn's
    ground (x -100..1000 in, y -600..600 in): a plane (grade 2, cross-slope 5 deg), two
    planks across the path (1 in square at x = 100 in, 2 in at 6 deg at x = 300 in), and a
    heightfield of 0.5 in waves on a 2 in grid (551 x 601 nodes, 2.6 MB)."""
    xs, ys = np.arange(-100.0, 1001.0, 2.0), np.arange(-600.0, 601.0, 2.0)
    x, y = np.meshgrid(xs, ys)
    waves = 0.5 * np.sin(2 * np.pi * x / 37.0) * np.cos(2 * np.pi * y / 53.0)
    return {
        "flat": Terrain(),
        "plane": Terrain("plane", 2.0, 5.0),
        "planks": Terrain("planks", planks=(Plank(1.0, 4.0, 0.25, 100.0, 0.0), Plank(2.0, 4.0, 0.5, 300.0, 6.0))),
        "heightfield": Terrain("heightfield", heightfield=Heightfield(waves, 2.0, xs[0], ys[0])),
    }


def time_kernel(packed, n_threads, repeats):
    """Best wall time (s) of running a packed batch, and the Euler steps it took."""
    best = np.inf
    for _ in range(repeats):
        start = time.perf_counter()
        out = run_packed(packed, DT_S, n_threads=n_threads)
        best = min(best, time.perf_counter() - start)
    return best, float(out[:, 1].sum())


def time_reference(n_rollouts):
    """Seconds per rollout of the NumPy reference stepper on the work unit."""
    params = vehicle_parameters()
    plan = plan_named(MANEUVER)
    peaks = np.linspace(*PEAK_RANGE, n_rollouts) if n_rollouts > 1 else [0.9]
    start = time.perf_counter()
    for peak in peaks:
        reference_rollout(params, plan, float(peak), DT_S)
    return (time.perf_counter() - start) / len(peaks)


def time_in_fresh_process(cache_dir):
    """Wall time (s) of a new Python process importing the package and simulating once."""
    env = dict(os.environ, NUMBA_CACHE_DIR=str(cache_dir))
    code = _FIRST_RESULT_SCRIPT.format(repo=str(REPO))
    start = time.perf_counter()
    done = subprocess.run([sys.executable, "-c", code], env=env, capture_output=True, text=True,
                          check=True)
    wall = time.perf_counter() - start
    return wall, float(done.stdout.strip().splitlines()[-1])


def cpu_model():
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                return line.split(":", 1)[1].strip()
    except OSError:
        pass
    return platform.processor() or platform.machine()


def terrain_cost(repeats):
    """ns per vehicle-step of the physical variant (rk4) on each of ``terrains()``, and the
    ratio to flat ground."""
    n_terrain = 512
    terrain_packs = {name: work_unit(n_terrain, model="physical", terrain=terrain)
                     for name, terrain in terrains().items()}
    for name in terrain_packs:  # compile (the heightfield grid is an argument)
        run_packed(work_unit(1, model="physical", terrain=terrains()[name]), DT_S)
    best = dict.fromkeys(terrain_packs, math.inf)
    for _ in range(repeats + 1):
        for name, packed in terrain_packs.items():
            seconds, steps = time_kernel(packed, 1, 1)
            best[name] = min(best[name], seconds / steps * 1e9)
    return {"batch": n_terrain, "model": "physical", "integrator": "rk4", "threads": 1,
            "ns_per_vehicle_step": best, "ratio_to_flat": {name: best[name] / best["flat"] for name in best}}


def terrain_cost_in_fresh_process(repeats):
    """``terrain_cost`` in a new Python process, which loads the kernels from the cache
    as a sweep's workers do. A process that has compiled them runs the separately
    compiled copies of the functions ``run_chunk`` calls (``run_chunk``'s own copies are
    weak symbols, resolved to those already loaded), which are not always the same
    machine code: the heightfield took 25-35 % longer that way until its cell lookup
    vectorized in both (README, "Speed")."""
    code = (f"import json, sys; sys.path.insert(0, {str(REPO / 'benchmarks')!r}); "
            f"import rollouts_per_second as b; print(json.dumps(b.terrain_cost({int(repeats)})))")
    done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    return json.loads(done.stdout.strip().splitlines()[-1])


def measure(quick):
    batch_sizes = [1, 16, 256] if quick else [1, 16, 64, 256, 1024, 4096, 8192]
    repeats = 1 if quick else 3
    results = {"rows": []}
    load_before = os.getloadavg()

    cold_walls = []
    for _ in range(1 if quick else COLD_STARTS):
        with tempfile.TemporaryDirectory() as cache:
            cold_walls.append(time_in_fresh_process(cache)[0])
            warm_wall, warm_in_process = time_in_fresh_process(cache)
    results["cold_start_to_first_result_s"] = min(cold_walls)
    results["cold_starts_to_first_result_s"] = cold_walls
    results["warm_start_to_first_result_s"] = warm_wall
    results["warm_import_and_first_result_in_process_s"] = warm_in_process

    run_packed(work_unit(1))  # load this process's kernels before timing
    for n in batch_sizes:
        packed = work_unit(n)
        row = {"batch": n}
        for threads in (1, 2):
            seconds, steps = time_kernel(packed, threads, repeats)
            row[f"seconds_{threads}t"] = seconds
            row[f"rollouts_per_s_{threads}t"] = n / seconds
            row[f"ns_per_vehicle_step_per_core_{threads}t"] = seconds * threads / steps * 1e9
        row["speedup_2t_over_1t"] = row["seconds_1t"] / row["seconds_2t"]
        results["rows"].append(row)

    reference_s = time_reference(1 if quick else 3)
    results["numpy_reference_s_per_rollout"] = reference_s
    results["numpy_reference_rollouts_per_s"] = 1.0 / reference_s
    best = max(results["rows"], key=lambda r: r["rollouts_per_s_2t"])
    results["best_kernel_rollouts_per_s"] = best["rollouts_per_s_2t"]
    results["best_kernel_batch"] = best["batch"]
    results["kernel_over_numpy_reference"] = best["rollouts_per_s_2t"] * reference_s
    best_1t = max(results["rows"], key=lambda r: r["rollouts_per_s_1t"])
    results["kernel_over_numpy_reference_per_core"] = best_1t["rollouts_per_s_1t"] * reference_s

    n_exit = 256 if quick else 1024
    full_s, full_steps = time_kernel(work_unit(n_exit), 2, repeats)
    exit_s, exit_steps = time_kernel(work_unit(n_exit, exit_at="liftoff"), 2, repeats)
    results["early_exit"] = {
        "batch": n_exit,
        "full_seconds": full_s,
        "exit_at_liftoff_seconds": exit_s,
        "steps_fraction": exit_steps / full_steps,
        "time_fraction": exit_s / full_s,
    }

    # every registered variant x integrator on the same work, 2 threads (quick: the thesis's
    # and the physical variant's Euler, the pair the cost ratio is stated for)
    n_pairs = 256 if quick else 1024
    pairs = ([("thesis", "euler"), ("physical", "euler")] if quick
             else [(model, method) for model in VARIANTS for method in INTEGRATORS])
    results["variants"] = []
    for model, method in pairs:
        packed = work_unit(n_pairs, model=model, integrator=method)
        run_packed(work_unit(1, model=model, integrator=method))  # compile before timing
        seconds, steps = time_kernel(packed, 2, repeats)
        results["variants"].append({
            "model": model, "integrator": method, "batch": n_pairs,
            "rollouts_per_s_2t": n_pairs / seconds,
            "ns_per_vehicle_step_per_core_2t": seconds * 2 / steps * 1e9,
            "ns_per_derivative_evaluation_per_core_2t":
                seconds * 2 / steps / INTEGRATORS[method].stages * 1e9})

    # the physical variant's cost per vehicle-step against the thesis's, 1 thread (steadier
    # than 2 on a shared machine), runs alternating, best of each
    best = {"thesis": math.inf, "physical": math.inf}
    packs = {model: work_unit(n_pairs, model=model, integrator="euler") for model in best}
    for _ in range(repeats + 2):
        for model, packed in packs.items():
            seconds, steps = time_kernel(packed, 1, 1)
            best[model] = min(best[model], seconds / steps * 1e9)
    results["physical_cost"] = {"batch": n_pairs, "integrator": "euler", "threads": 1,
                                "thesis_ns_per_vehicle_step": best["thesis"],
                                "physical_ns_per_vehicle_step": best["physical"],
                                "ratio": best["physical"] / best["thesis"]}

    # terrain's cost on the physical variant (its default rk4), per vehicle-step, 1 thread,
    # runs alternating, best of each, in a fresh process; not in quick mode (its compile
    # alone takes minutes)
    results["terrain_cost"] = None if quick else terrain_cost_in_fresh_process(repeats)

    results["machine"] = {
        "cpu_model": cpu_model(),
        "cpu_count": os.cpu_count(),
        "python": platform.python_version(),
        "numpy": np.__version__,
        "numba": numba.__version__,
        "llvmlite": llvmlite.__version__,
        "numba_cpu_name": numba.config.CPU_NAME,
        "prefers_512_bit_vectors": "-prefer-256-bit" in (numba.config.CPU_FEATURES or ""),
        "load_average_before": load_before,
        "load_average_after": os.getloadavg(),
    }
    results["work_unit"] = {"maneuver": MANEUVER, "peak_throttle_range": PEAK_RANGE, "dt_s": DT_S,
                            "steps_per_rollout": STEPS_PER_ROLLOUT}
    results["quick"] = quick
    return results


def print_table(results, out=sys.stdout):
    print(f"J-turn, {STEPS_PER_ROLLOUT} Euler steps per rollout; {results['machine']['cpu_model']}, "
          f"{results['machine']['cpu_count']} cores; load {results['machine']['load_average_before'][0]:.2f}"
          f" -> {results['machine']['load_average_after'][0]:.2f}", file=out)
    print(f"{'batch':>6} {'ns/veh-step/core 1t':>20} {'2t':>8} {'rollouts/s 1t':>14} {'2t':>9} "
          f"{'2t/1t':>6} {'2t x numpy 1 core':>18}", file=out)
    reference_s = results["numpy_reference_s_per_rollout"]
    for row in results["rows"]:
        print(f"{row['batch']:>6} {row['ns_per_vehicle_step_per_core_1t']:>20.1f} "
              f"{row['ns_per_vehicle_step_per_core_2t']:>8.1f} {row['rollouts_per_s_1t']:>14.0f} "
              f"{row['rollouts_per_s_2t']:>9.0f} {row['speedup_2t_over_1t']:>6.2f} "
              f"{row['rollouts_per_s_2t'] * reference_s:>18.0f}", file=out)
    print("model variant x integrator (batch "
          f"{results['variants'][0]['batch']}, 2 threads, same work):", file=out)
    print(f"{'model':>21} {'integrator':>20} {'rollouts/s':>11} {'ns/veh-step/core':>17} "
          f"{'ns/derivative':>14} {'x thesis euler':>15}", file=out)
    base = results["variants"][0]["ns_per_vehicle_step_per_core_2t"]
    for row in results["variants"]:
        print(f"{row['model']:>21} {row['integrator']:>20} {row['rollouts_per_s_2t']:>11.0f} "
              f"{row['ns_per_vehicle_step_per_core_2t']:>17.1f} "
              f"{row['ns_per_derivative_evaluation_per_core_2t']:>14.1f} "
              f"{row['ns_per_vehicle_step_per_core_2t'] / base:>15.2f}", file=out)
    cost = results["physical_cost"]
    print(f"physical / thesis per vehicle-step (Euler, batch {cost['batch']}, 1 thread, best of "
          f"alternating runs): {cost['physical_ns_per_vehicle_step']:.1f} / "
          f"{cost['thesis_ns_per_vehicle_step']:.1f} ns = {cost['ratio']:.2f}", file=out)
    terrain = results["terrain_cost"] or {"batch": "-", "ns_per_vehicle_step": {}, "ratio_to_flat": {}}
    print(f"terrain on the physical variant (rk4, batch {terrain['batch']}, 1 thread, best of alternating "
          f"runs, a fresh process), ns per vehicle-step and x flat: " + ", ".join(
              f"{name} {ns:.1f} ({terrain['ratio_to_flat'][name]:.2f})"
              for name, ns in terrain["ns_per_vehicle_step"].items()), file=out)
    print(f"NumPy reference stepper: {reference_s:.3f} s per rollout "
          f"({1 / reference_s:.3f} rollouts/s, 1 core)", file=out)
    print(f"best kernel: {results['best_kernel_rollouts_per_s']:.0f} rollouts/s at batch "
          f"{results['best_kernel_batch']} on 2 threads = {results['kernel_over_numpy_reference']:.0f} x the "
          f"NumPy reference on 1 core; core for core {results['kernel_over_numpy_reference_per_core']:.0f} x",
          file=out)
    print(f"cold start to first result (empty cache, compile included): "
          f"{results['cold_start_to_first_result_s']:.1f} s (best of "
          f"{', '.join(f'{t:.1f}' for t in results['cold_starts_to_first_result_s'])}); warm cache, new process: "
          f"{results['warm_start_to_first_result_s']:.2f} s", file=out)
    ee = results["early_exit"]
    print(f"early exit at lift-off, batch {ee['batch']}: {ee['steps_fraction']:.3f} of the steps, "
          f"{ee['time_fraction']:.3f} of the time", file=out)


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0],
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--quick", action="store_true",
                        help="small batches and one repeat (for CI: checks the script runs)")
    parser.add_argument("--json", type=Path, default=None, metavar="FILE",
                        help="where to write the figures (default: benchmarks/results/"
                             "rollouts_per_second[_quick].json)")
    args = parser.parse_args(argv)
    results = measure(args.quick)
    print_table(results)
    path = args.json or REPO / "benchmarks" / "results" / (
        "rollouts_per_second_quick.json" if args.quick else "rollouts_per_second.json")
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(json.dumps(results, indent=2))
    print(f"figures written to {path}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
