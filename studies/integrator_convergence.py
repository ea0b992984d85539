"""How converged is the thesis's 1 ms Euler? The J-turn lift-off threshold against the step.

For each registered integrator and each step (4, 2, 1, 0.5, 0.25 ms), the smallest
peak throttle at which a tire of the thesis vehicle lifts off in the listing's J-turn
(plan02), found by a scan and a bisection to ``--tolerance``. Writes
``convergence.parquet`` (one row per integrator and step, with the commanded axle speed
in rpm and the difference from the finest run of the same integrator) and
``summary.md``.

    python -m studies.integrator_convergence --out results/convergence
"""

import argparse
import sys
import time
from pathlib import Path

import numpy as np
import pandas as pd

from kernels.integrators import INTEGRATORS
from sweeper import Rollout, __version__, simulate
from sweeper.model.thesis_vehicle import thesis_defaults

STEPS_S = (0.004, 0.002, 0.001, 0.0005, 0.00025)
SCAN = np.round(np.arange(0.80, 0.96 + 1e-9, 0.01), 10)
"""Peak throttles scanned first (the lift-off threshold of the thesis vehicle is near 0.88)."""


def liftoff_threshold(integrator, dt_s, tolerance):
    """Smallest peak throttle (to ``tolerance``) whose J-turn lifts a tire, and the rollouts it took.

    The scan finds the first lifted peak; bisection narrows the bracket below it. None if
    no scanned peak lifts a tire.
    """
    def lifts(peaks):
        rollouts = [Rollout("jturn", float(p), exit_at="liftoff", integrator=integrator) for p in peaks]
        return (simulate(rollouts, dt_s)["status"] != "finished").to_numpy()

    lifted = lifts(SCAN)
    runs = len(SCAN)
    if not lifted.any():
        return None, runs
    k = int(np.argmax(lifted))
    if k == 0:
        raise ValueError(f"{integrator} at dt {dt_s} s lifts off already at {SCAN[0]}: widen the scan")
    low, high = float(SCAN[k - 1]), float(SCAN[k])
    while high - low > tolerance:
        # four probes per round, one batch
        probes = np.linspace(low, high, 6)[1:-1]
        result = lifts(probes)
        runs += len(probes)
        j = int(np.argmax(result)) if result.any() else len(probes)
        low = float(probes[j - 1]) if j > 0 else low
        high = float(probes[j]) if j < len(probes) else high
    return high, runs


def convergence_table(tolerance=1e-4, integrators=tuple(INTEGRATORS), steps_s=STEPS_S):
    """One row per integrator and step: lift-off threshold (throttle and rpm) and its
    difference from the finest step's (rpm)."""
    rpm_per_throttle = thesis_defaults()["motor_no_load_speed_rpm"]
    rows = []
    for method in integrators:
        for dt_s in steps_s:
            start = time.perf_counter()
            peak, runs = liftoff_threshold(method, dt_s, tolerance)
            rows.append({"integrator": method, "order": INTEGRATORS[method].order, "dt_s": dt_s,
                         "liftoff_peak_throttle": np.nan if peak is None else peak,
                         "liftoff_commanded_axle_speed_rpm":
                             np.nan if peak is None else peak * rpm_per_throttle,
                         "rollouts": runs, "seconds": time.perf_counter() - start})
    table = pd.DataFrame(rows)
    finest = table.loc[table.groupby("integrator")["dt_s"].idxmin()].set_index("integrator")
    table["difference_from_finest_rpm"] = (table["liftoff_commanded_axle_speed_rpm"]
                                           - table["integrator"].map(finest["liftoff_commanded_axle_speed_rpm"]))
    table["tolerance_rpm"] = tolerance * rpm_per_throttle
    return table


def summary_markdown(table, tolerance):
    rpm = tolerance * thesis_defaults()["motor_no_load_speed_rpm"]
    lines = [
        "# J-turn lift-off threshold against the integrator and its step",
        "",
        f"rollover-sweeper {__version__}; thesis vehicle (listing values), plan02 (J-turn), "
        f"smallest peak throttle at which a tire lifts off, to ±{tolerance:g} throttle "
        f"(±{rpm:.2f} rpm). Columns: step dt; lift-off commanded axle speed (rpm) and, in "
        "brackets, its difference from the same integrator at the finest step.",
        "",
        "| dt (ms) | " + " | ".join(f"{m} (order {INTEGRATORS[m].order})"
                                    for m in table["integrator"].unique()) + " |",
        "|---|" + "---|" * table["integrator"].nunique(),
    ]
    for dt_s, group in table.groupby("dt_s", sort=False):
        cells = [f"{r.liftoff_commanded_axle_speed_rpm:.2f} ({r.difference_from_finest_rpm:+.2f})"
                 for r in group.itertuples()]
        lines.append(f"| {dt_s * 1000:g} | " + " | ".join(cells) + " |")
    lines.append("")
    return "\n".join(lines)


def main(argv=None):
    parser = argparse.ArgumentParser(
        prog="python -m studies.integrator_convergence",
        description="J-turn lift-off threshold of the thesis vehicle for every integrator at "
                    "steps of 4, 2, 1, 0.5 and 0.25 ms: how converged the listing's 1 ms Euler is.")
    parser.add_argument("--out", required=True, metavar="DIR",
                        help="folder for convergence.parquet and summary.md (created if missing)")
    parser.add_argument("--tolerance", type=float, default=1e-4, metavar="THROTTLE",
                        help="bisection tolerance in peak throttle (default 1e-4 = 0.05 rpm)")
    args = parser.parse_args(argv)
    out = Path(args.out)
    if out.exists() and not out.is_dir():
        parser.exit(2, f"{parser.prog}: error: --out {out} is a file, not a folder\n")
    if not 0 < args.tolerance < 0.01:
        parser.exit(2, f"{parser.prog}: error: --tolerance must be in (0, 0.01), got {args.tolerance}\n")
    out.mkdir(parents=True, exist_ok=True)
    table = convergence_table(args.tolerance)
    table.to_parquet(out / "convergence.parquet", index=False)
    (out / "summary.md").write_text(summary_markdown(table, args.tolerance))
    print(summary_markdown(table, args.tolerance))
    return 0


if __name__ == "__main__":
    sys.exit(main())
