"""``sweeper run``: run a sweep spec (TOML) into a resumable Parquet folder."""

import argparse
import dataclasses
import sys

from ..run.progress import progress_enabled
from ..sweeps.chunks import ChunkFailed
from ..sweeps.spec import check_settings, read_spec
from ..sweeps.sweeping import WorkerDied, run_sweep
from .common import add_parallel_options

HELP = "run a sweep spec (TOML) into a Parquet results folder; rerun to resume"

EPILOG = """examples:
  sweeper run studies/example_sweep.toml --out results/example
  sweeper run studies/example_sweep.toml --out results/example --jobs 4
  sweeper run studies/example_sweep.toml --out results/example --chunk-size 1024 --quiet
  sweeper run studies/example_sweep.toml --out results/example --backend dask --scheduler tcp://10.0.0.5:8786
  sweeper run studies/cross_slope_sweep.toml --out results/cross_slope   # physical model, [terrain] section

Running the same spec into the same folder again computes only what is missing
(after a crash, a kill or Ctrl-C). The spec chooses the model variant ([sweep] model)
and the ground ([terrain]). The spec format is in docs/sweep_spec.md; read the
results with pandas.read_parquet(DIR) or sweeper.load_results(DIR), and see what a
folder holds with `sweeper info DIR`.
"""


def add_parser(subparsers):
    parser = subparsers.add_parser(
        "run", help=HELP, description=HELP + ".", epilog=EPILOG,
        formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("spec", metavar="SPEC.toml",
                        help="the sweep spec, e.g. studies/example_sweep.toml")
    parser.add_argument("--out", required=True, metavar="DIR",
                        help="results folder (created if missing), e.g. --out results/example")
    add_parallel_options(parser)
    parser.add_argument("--chunk-size", type=int, default=None, metavar="N",
                        help="rollouts per kernel batch and per part file, overriding the spec's "
                             "chunk_size (results do not depend on it), e.g. --chunk-size 1024")
    parser.add_argument("--overwrite", action="store_true",
                        help="discard the results already in DIR (another spec's included) and start afresh")
    parser.add_argument("--quiet", action="store_true",
                        help="no progress bar and no notes; errors only (the default when stderr "
                             "is not a terminal)")
    parser.set_defaults(run=main)
    return parser


def main(args):
    spec = read_spec(args.spec)
    if args.chunk_size is not None:
        spec = dataclasses.replace(spec, chunk_size=args.chunk_size)
        check_settings(spec)
    show = progress_enabled(False if args.quiet else None)
    args.on_interrupt = f"; completed chunks are in {args.out}; run the same command again to resume"
    try:
        report = run_sweep(spec, args.out, n_jobs=args.jobs, backend=args.backend,
                           scheduler=args.scheduler, progress=show, overwrite=args.overwrite,
                           notify=None if args.quiet else _note)
    except (ChunkFailed, WorkerDied) as err:
        print(f"sweeper: error: {err}", file=sys.stderr)
        return 1
    except PermissionError as err:
        print(f"sweeper: error: cannot write {args.out}: {err}", file=sys.stderr)
        return 2
    if show and report.n_computed == 0:
        print(f"{report.n_rollouts} rollouts in {report.folder}, all found done", file=sys.stderr)
    elif show:
        print(f"{report.n_rollouts} rollouts in {report.folder} ({report.n_reused} found done, "
              f"{report.n_computed} computed in {report.compute_s:.1f} s, "
              f"{report.rollouts_per_s:,.0f} rollouts/s, {report.workers})", file=sys.stderr)
    return 0


def _note(text):
    print(f"sweeper: {text}", file=sys.stderr)
