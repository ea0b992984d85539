"""``sweeper simulate``: one rollout, its summary printed, its trajectory optionally saved."""

import argparse
import os
import sys
from pathlib import Path

from kernels.integrators import INTEGRATORS
from kernels.layout import EXIT_MODES
from kernels.models import DEFAULT_MODEL, VARIANTS

from ..model.maneuvers import load_plan, plan_names
from ..model.rollout import Rollout
from ..model.terrain import FLAT, parse_terrain
from ..model.thesis_vehicle import THESIS_DT_S
from ..model.vehicle import parameter_names
from ..run.simulation import DEFAULT_OVERTURN_ROLL_DEG, simulate, trajectory
from ..sweeps.provenance import provenance, write_parquet
from ..sweeps.spec import check_peak_throttle
from .common import parse_overrides

HELP = "simulate one rollout of the thesis vehicle and print its lift-off summary"

EPILOG = """examples:
  sweeper simulate --maneuver jturn --peak-throttle 0.9
  sweeper simulate --maneuver lane_change --peak-throttle 1.02 --set tire_stiffness_lbf_per_in=20
  sweeper simulate --maneuver jturn --peak-throttle 1.0 --trajectory jturn.parquet --every 10
  sweeper simulate --model physical --maneuver jturn --peak-throttle 0.8 --terrain plane,cross_slope_deg=10
  sweeper simulate --model physical --maneuver straight --peak-throttle 0.8 \
      --terrain planks,height_in=1,width_in=4,x_in=300
  sweeper simulate --model physical --set drive=torque --maneuver torque_plan.toml --peak-throttle 1

terrain for --terrain (the `physical` variants; `thesis` has the listing's ground only):
  flat | plane,grade_deg=G,cross_slope_deg=C[,tilt_rate_deg_per_s=R][,friction_scale=F]
  | planks,height_in=H[,width_in=W,edge_radius_in=E,x_in=X,angle_deg=A][,plane fields]
  | FILE.toml with a [terrain] table (several planks: [[terrain.planks]])

parameters for --set (units in the names):
  """ + "\n  ".join(parameter_names())


def add_parser(subparsers):
    parser = subparsers.add_parser(
        "simulate", help=HELP, description=HELP + ".", epilog=EPILOG,
        formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--maneuver", default="jturn", metavar="NAME",
                        help=f"throttle plan: {', '.join(plan_names())}, or a plan file (.toml, .csv: "
                             f"times_s, left, right) (default: jturn)")
    parser.add_argument("--terrain", default=None, metavar="TERRAIN",
                        help="the ground (see below; default: flat)")
    parser.add_argument("--peak-throttle", type=float, default=0.9, metavar="X",
                        help="peak throttle multiplying the plan, the listing's 'speed'; "
                             "x motor_no_load_speed_rpm (500 rpm for the thesis vehicle) = commanded "
                             "axle speed (default: 0.9)")
    parser.add_argument("--set", action="append", default=[], metavar="NAME=VALUE",
                        help="override a vehicle parameter (repeatable), e.g. cg_height_above_axle_in=12")
    parser.add_argument("--exit-at", choices=EXIT_MODES, default="never",
                        help="stop the rollout at this event (default: never)")
    parser.add_argument("--model", choices=tuple(VARIANTS), default=DEFAULT_MODEL,
                        help=f"model variant (default: {DEFAULT_MODEL}, the listing as written)")
    parser.add_argument("--integrator", choices=tuple(INTEGRATORS), default=None,
                        help="integrator (default: the model's own; thesis: euler, the listing's)")
    parser.add_argument("--dt", type=float, default=THESIS_DT_S, metavar="S",
                        help=f"integrator step in seconds (default: {THESIS_DT_S})")
    parser.add_argument("--overturn-roll-deg", type=float, default=DEFAULT_OVERTURN_ROLL_DEG,
                        metavar="DEG", help="|roll| that counts as overturned (default: 90)")
    parser.add_argument("--trajectory", metavar="FILE.parquet",
                        help="also write the time history (states, throttles, torques, tire forces) here")
    parser.add_argument("--every", type=int, default=10, metavar="K",
                        help="with --trajectory: keep every K-th step (default: 10)")
    parser.set_defaults(run=main)
    return parser


def main(args):
    check_peak_throttle(args.peak_throttle, "--peak-throttle")
    maneuver = args.maneuver
    if maneuver.endswith((".toml", ".csv")):
        maneuver = load_plan(maneuver)
    terrain = parse_terrain(args.terrain) if args.terrain is not None else None
    rollout = Rollout(maneuver, args.peak_throttle, parse_overrides(args.set), args.exit_at,
                      model=args.model, integrator=args.integrator, terrain=terrain)
    if args.trajectory:
        target = trajectory_target(args.trajectory)
        frame = trajectory(rollout, args.dt, args.every, args.overturn_roll_deg)
        summary = frame.attrs["summary"]
        record = provenance("sweeper simulate", {
            "maneuver": args.maneuver, "peak_throttle": args.peak_throttle, "set": list(args.set),
            "exit_at": args.exit_at, "every": args.every,
            "terrain": (terrain or FLAT).to_dict()}, model=args.model,
            integrator=args.integrator, dt_s=args.dt, overturn_roll_deg=args.overturn_roll_deg)
        write_atomically(target, lambda path: write_parquet(frame, path, record))
    else:
        summary = simulate(rollout, args.dt, args.overturn_roll_deg).iloc[0].to_dict()
    print_summary(summary)
    if args.trajectory:
        print(f"trajectory: {args.trajectory} ({len(frame)} rows)")
    return 0


def trajectory_target(name):
    """The path ``--trajectory`` names, checked before anything runs: a file in an existing folder."""
    target = Path(name)
    if target.is_dir():
        raise ValueError(f"--trajectory {name}: is a folder; give a file name, e.g. {target / 'trajectory.parquet'}")
    folder = target.parent
    if not folder.is_dir():
        what = "is not a folder" if folder.exists() else "does not exist"
        raise ValueError(f"--trajectory {name}: the folder {folder} {what}; create it first or choose another")
    return target


def write_atomically(target, write):
    """Call ``write(path)`` on a hidden temporary file next to ``target``, then rename it to
    ``target``: an interrupted or failed write leaves no half-written file."""
    temporary = target.with_name(f".{target.name}.tmp-{os.getpid()}")
    try:
        write(temporary)
        os.replace(temporary, target)
    except OSError as err:
        raise ValueError(f"cannot write {target}: {err.strerror or err}") from None
    finally:
        temporary.unlink(missing_ok=True)


def print_summary(summary, out=None):
    """Print a summary row as aligned 'name  value' lines (to stdout by default)."""
    out = sys.stdout if out is None else out
    width = max(len(k) for k in summary)
    for name, value in summary.items():
        if isinstance(value, float):
            text = "-" if value != value else f"{value:.6g}"
        else:
            text = "-" if value is None else str(value)
        print(f"{name:<{width}}  {text}", file=out)
