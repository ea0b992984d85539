"""Time a Sobol' study of the critical speeds: 8 uncertain parameters, N = 512 (issue 12).

The Saltelli/Sobol' design with second-order indices has N (2 D + 2) = 512 x 18 = 9,216
configurations, each searched for lift-off and overturn in the J-turn. The kernel is
compiled (or loaded from Numba's cache) first, so the time is warm. Writes the figures
and the machine's facts to ``benchmarks/results/uncertainty_sobol.json`` and the study
folder to ``--out`` (default: a temporary folder).

Run: ``python benchmarks/uncertainty_sobol.py [--n 512] [--jobs N] [--out DIR]``
"""

import argparse
import json
import os
import platform
import tempfile
import time
from pathlib import Path

from studies.rollover_probability import DEFAULT_UNCERTAINTY
from sweeper.run.parallel import available_cores, warm_kernel
from sweeper.uncertainty import run_uncertainty, uncertainty_spec

PARAMETERS = ("cg_height_above_axle_in", "chassis_mass_lbm", "chassis_roll_inertia_lbm_in2",
              "tire_stiffness_lbf_per_in", "tire_damping_lbf_s_per_in", "tire_adhesion_coeff",
              "motor_stall_torque_in_lbf", "motor_no_load_speed_rpm")
"""Eight of the study's ten uncertain parameters (the pitch and yaw inertias left out)."""

RESULTS = Path(__file__).resolve().parent / "results" / "uncertainty_sobol.json"


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--n", type=int, default=512, help="Sobol' base sample N (default 512)")
    parser.add_argument("--jobs", type=int, default=None)
    parser.add_argument("--out", default=None, help="study folder (default: a temporary one)")
    parser.add_argument("--no-save", action="store_true", help="do not write the JSON figures")
    args = parser.parse_args(argv)
    spec = uncertainty_spec({name: DEFAULT_UNCERTAINTY[name] for name in PARAMETERS}, method="sobol",
                            samples=args.n, second_order=True, seed=2026, events=("liftoff", "overturn"),
                            name="benchmark_sobol")
    warm_kernel()
    with tempfile.TemporaryDirectory() as scratch:
        out = Path(args.out) if args.out else Path(scratch) / "study"
        started = time.perf_counter()
        report = run_uncertainty(spec, out, n_jobs=args.jobs, overwrite=True, figures=True)
        elapsed = time.perf_counter() - started
        figures = {
            "n_base_samples": args.n, "n_parameters": len(PARAMETERS), "n_configurations": report.n_samples,
            "events": ["liftoff", "overturn"], "maneuver": "jturn", "elapsed_s": round(elapsed, 2),
            "compute_s": round(report.compute_s, 2), "n_rollouts": report.n_rollouts,
            "rollouts_per_s": round(report.n_rollouts / report.compute_s, 1), "workers": report.workers,
            "chunk_size": report.chunk_size, "cores": available_cores(), "cpu": platform.processor() or
            platform.machine(), "load_average_1min": round(os.getloadavg()[0], 2),
        }
    print(json.dumps(figures, indent=1))
    if not args.no_save:
        RESULTS.parent.mkdir(exist_ok=True)
        RESULTS.write_text(json.dumps(figures, indent=1) + "\n")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
