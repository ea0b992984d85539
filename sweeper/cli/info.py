"""``sweeper info``: what a results folder holds (rollouts, statuses, spec, metadata)."""

import argparse
import json
import sys
from pathlib import Path

from ..sweeps.storage import scan_folder, status_counts

HELP = "show what a sweep results folder holds: rollouts done, statuses, the spec, metadata"

EPILOG = """examples:
  sweeper info results/example
  sweeper info results/example --json
"""


def add_parser(subparsers):
    parser = subparsers.add_parser(
        "info", help=HELP, description=HELP + ".", epilog=EPILOG,
        formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("folder", metavar="DIR", help="a folder written by `sweeper run`")
    parser.add_argument("--json", action="store_true",
                        help="print everything as one JSON object (metadata, counts, parts)")
    parser.set_defaults(run=main)
    return parser


def main(args):
    folder = Path(args.folder)
    if not folder.is_dir():
        raise FileNotFoundError(f"no sweep folder at {folder}")
    scan = scan_folder(folder)
    if scan.metadata is None:
        raise ValueError(f"{folder} holds no sweep results")
    info = folder_info(scan)
    if args.json:
        json.dump(info, sys.stdout, indent=1)
        print()
    else:
        print_info(info)
    return 0


def folder_info(scan):
    """A JSON-ready summary of a FolderScan."""
    meta = scan.metadata
    n = meta["n_rollouts"]
    return {
        "folder": str(scan.path),
        "n_rollouts": n,
        "n_done": scan.n_done,
        "n_missing": n - scan.n_done,
        "complete": scan.n_done == n,
        "n_parts": len(scan.parts),
        "damaged_parts": {part.path.name: part.problem for part in scan.damaged},
        "temporary_files": [p.name for p in scan.temporary],
        "foreign_files": [p.name for p in scan.foreign],
        "status_counts": status_counts(scan),
        "metadata": meta,
    }


def print_info(info, out=None):
    """Print a folder_info summary as aligned 'label  value' lines, then the spec."""
    out = out or sys.stdout
    meta = info["metadata"]
    spec = meta["spec"]
    n, done = info["n_rollouts"], info["n_done"]
    statuses = ", ".join(f"{name} {count}" for name, count in sorted(info["status_counts"].items())) or "-"
    lines = [
        ("folder", info["folder"]),
        ("sweep", f"{spec['name']} (spec hash {meta['spec_hash'][:16]})"),
        ("rollouts", f"{n} in the spec, {done} done ({100 * done / n:.1f}%), {n - done} missing"),
        ("parts", f"{info['n_parts']} complete, {len(info['damaged_parts'])} damaged, "
                  f"{len(info['temporary_files'])} temporary"),
        ("statuses", statuses),
        ("model", f"{meta['model_variant']}; {meta['integrator']}, dt {meta['dt_s']} s; "
                  f"overturned beyond {meta['overturn_roll_deg']} deg of roll"),
        ("software", f"rollover-sweeper {meta['package_version']}, kernel sources "
                     f"{meta['kernel_sources_digest']}, git {meta['git_commit'] or '-'}"
                     f"{' (modified tree)' if meta.get('git_tree_modified') else ''}"),
    ]
    width = max(len(label) for label, _ in lines)
    for label, value in lines:
        print(f"{label:<{width}}  {value}", file=out)
    for name, problem in info["damaged_parts"].items():
        print(f"{'':<{width}}  damaged: {name}: {problem}", file=out)
    print("spec", file=out)
    for key, value in spec.items():
        if value not in (None, "", [], {}):
            print(f"  {key} = {json.dumps(value)}", file=out)
