"""Peak memory and throughput of a large sweep: N short rollouts into a Parquet folder.

Memory must be bounded by the chunk size, not the sweep size. This runs a grid of N
rollouts (default 1,000,000) of a very short plan (default 0.05 s, 51 Euler steps)
through ``sweeper.run_sweep`` and reports:

* rollouts/s over the chunk computations (and the whole call, validation and the
  spec hash included);
* peak RSS of this process and of its largest worker (``resource.getrusage``,
  ``RUSAGE_SELF`` and ``RUSAGE_CHILDREN`` once the workers have exited);
* the peak of the process tree's summed RSS, sampled every 50 ms (psutil, if present).

    python benchmarks/sweep_memory.py              # the million
    python benchmarks/sweep_memory.py --quick      # 20,000 rollouts, a smoke test

Results also go to benchmarks/results/sweep_memory-<N>.json. Not part of the tests.
"""

import argparse
import json
import resource
import shutil
import sys
import tempfile
import threading
from pathlib import Path

import numpy as np

from sweeper import Plan, run_sweep, sweep_spec
from sweeper.sweeps.storage import scan_folder

RESULTS = Path(__file__).resolve().parent / "results"


def grid_of(n_rollouts, duration_s):
    """A grid of n_rollouts (a multiple of 1000): peak throttle x 1000 vehicles."""
    plan = Plan("burst", (0.0, duration_s / 2, duration_s), (0.0, 1.0, 1.0), (0.0, 1.0, 0.5),
                f"{duration_s} s: up to the peak in half of it, then the right side halved")
    return {
        "maneuver": [plan],
        "peak_throttle": np.linspace(0.5, 1.5, n_rollouts // 1000).tolist(),
        "cg_height_above_axle_in": np.linspace(6.0, 15.0, 10).tolist(),
        "tire_stiffness_lbf_per_in": np.linspace(10.0, 28.0, 10).tolist(),
        "tire_adhesion_coeff": np.linspace(0.4, 1.3, 10).tolist(),
    }


class TreeMemory:
    """Samples the summed RSS of this process and its descendants in a thread."""

    def __init__(self, every_s=0.05):
        try:
            import psutil
        except ImportError:
            self.psutil = None
            return
        self.psutil = psutil
        self.every_s = every_s
        self.peak_bytes = 0
        self._stop = threading.Event()
        self._thread = threading.Thread(target=self._run, daemon=True)

    def _run(self):
        me = self.psutil.Process()
        while not self._stop.is_set():
            total = 0
            for process in [me, *me.children(recursive=True)]:
                try:
                    total += process.memory_info().rss
                except self.psutil.Error:
                    pass
            self.peak_bytes = max(self.peak_bytes, total)
            self._stop.wait(self.every_s)

    def __enter__(self):
        if self.psutil:
            self._thread.start()
        return self

    def __exit__(self, *exc):
        if self.psutil:
            self._stop.set()
            self._thread.join()


def shut_down_workers():
    """Let loky's workers exit, so that RUSAGE_CHILDREN covers them."""
    from joblib.externals.loky import get_reusable_executor
    get_reusable_executor().shutdown(wait=True)


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--n", type=int, default=1_000_000, help="rollouts, a multiple of 1000")
    parser.add_argument("--quick", action="store_true", help="20,000 rollouts")
    parser.add_argument("--duration-s", type=float, default=0.05, help="plan length, s")
    parser.add_argument("--jobs", type=int, default=None, help="cores (default: all)")
    parser.add_argument("--chunk-size", type=int, default=None, help="default: automatic")
    parser.add_argument("--out", type=Path, help="results folder (default: a temporary one, deleted)")
    args = parser.parse_args(argv)
    n = 20_000 if args.quick else args.n
    if n % 1000 or n < 1000:
        parser.error("--n must be a positive multiple of 1000")

    out = args.out or Path(tempfile.mkdtemp(prefix="sweep-memory-")) / "results"
    spec = sweep_spec(grid=grid_of(n, args.duration_s), chunk_size=args.chunk_size,
                      name=f"memory-{n}")
    with TreeMemory() as tree:
        report = run_sweep(spec, out, n_jobs=args.jobs, overwrite=True)
        shut_down_workers()
    scan = scan_folder(out)
    size_bytes = sum(p.path.stat().st_size for p in scan.parts)
    assert scan.n_done == n and not scan.damaged, "the sweep is incomplete"
    mib = 1024.0  # ru_maxrss is in KiB on Linux
    figures = {
        "n_rollouts": n,
        "plan_duration_s": args.duration_s,
        "euler_steps_per_rollout": int(round(args.duration_s / 0.001)) + 1,
        "chunk_size": report.chunk_size,
        "n_parts": len(scan.parts),
        "workers": report.workers,
        "elapsed_s": round(report.elapsed_s, 2),
        "compute_s": round(report.compute_s, 2),
        "rollouts_per_s": round(report.rollouts_per_s),
        "rollouts_per_s_whole_call": round(n / report.elapsed_s),
        "parent_peak_rss_mib": round(resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / mib, 1),
        "largest_worker_peak_rss_mib": round(resource.getrusage(resource.RUSAGE_CHILDREN).ru_maxrss / mib, 1),
        "tree_peak_rss_mib_sampled": round(tree.peak_bytes / 2**20, 1) if tree.psutil else None,
        "parquet_mib": round(size_bytes / 2**20, 1),
    }
    width = max(map(len, figures))
    for name, value in figures.items():
        print(f"{name:<{width}}  {value}")
    RESULTS.mkdir(exist_ok=True)
    (RESULTS / f"sweep_memory-{n}.json").write_text(json.dumps(figures, indent=1) + "\n")
    if args.out is None:
        shutil.rmtree(out.parent)
    return 0


if __name__ == "__main__":
    sys.exit(main())
