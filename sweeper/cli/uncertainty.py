"""``sweeper uncertainty``: run an uncertainty spec (TOML) into a resumable study folder."""

import argparse
import dataclasses
import sys

from ..run.progress import progress_enabled
from ..sweeps.chunks import ChunkFailed
from ..sweeps.sweeping import WorkerDied
from ..uncertainty.running import run_uncertainty
from ..uncertainty.spec import read_uncertainty_spec, uncertainty_spec
from .common import add_parallel_options

HELP = ("Monte Carlo, Sobol' or Morris study of the critical speeds under uncertain parameters "
        "(TOML spec) into a folder; rerun to resume")

EPILOG = """examples:
  sweeper uncertainty studies/rollover_probability.toml --out results/probability
  sweeper uncertainty SPEC.toml --out DIR --jobs 2 --chunk-size 64
  sweeper uncertainty SPEC.toml --out DIR --backend dask --scheduler tcp://10.0.0.5:8786

Running the same spec into the same folder again computes only the missing samples
(after a crash, a kill or Ctrl-C), then rewrites the analysis. DIR/samples is a
Parquet dataset, one row per sample and maneuver; the analysis tables, summary.md
and figures/ sit beside it. The spec format is in docs/uncertainty.md.
"""


def add_parser(subparsers):
    parser = subparsers.add_parser(
        "uncertainty", help=HELP, description=HELP + ".", epilog=EPILOG,
        formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("spec", metavar="SPEC.toml", help="the uncertainty spec (docs/uncertainty.md)")
    parser.add_argument("--out", required=True, metavar="DIR",
                        help="study folder (created if missing), e.g. --out results/probability")
    add_parallel_options(parser)
    parser.add_argument("--chunk-size", type=int, default=None, metavar="N",
                        help="samples per task and per part file, overriding the spec's (results do not "
                             "depend on it)")
    parser.add_argument("--no-figures", action="store_true", help="write the tables and summary.md only")
    parser.add_argument("--overwrite", action="store_true",
                        help="discard what DIR holds (another study's samples included) and start afresh")
    parser.add_argument("--quiet", action="store_true", help="no progress bar and no notes; errors only")
    parser.set_defaults(run=main)
    return parser


def main(args):
    spec = read_uncertainty_spec(args.spec)
    if args.chunk_size is not None:
        if args.chunk_size < 1:
            raise ValueError(f"--chunk-size must be an integer >= 1, got {args.chunk_size}")
        spec = dataclasses.replace(spec, chunk_size=args.chunk_size)
    show = progress_enabled(False if args.quiet else None)
    try:
        report = run_uncertainty(spec, args.out, n_jobs=args.jobs, backend=args.backend,
                                 scheduler=args.scheduler, progress=show, overwrite=args.overwrite,
                                 figures=not args.no_figures)
    except (ChunkFailed, WorkerDied) as err:
        print(f"sweeper: error: {err}", file=sys.stderr)
        return 1
    except PermissionError as err:
        print(f"sweeper: error: cannot write {args.out}: {err}", file=sys.stderr)
        return 2
    if show:
        print(f"{report.n_samples} samples in {report.folder} ({report.n_reused} found done, "
              f"{report.n_computed} computed in {report.compute_s:.1f} s, {report.n_rollouts:,} rollouts "
              f"in all, {report.workers}); summary: {report.folder / 'summary.md'}", file=sys.stderr)
    return 0


__all__ = ["add_parser", "main", "uncertainty_spec"]
