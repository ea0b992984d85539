"""Helpers shared by the sub-commands."""

from ..run.parallel import BACKENDS, available_cores


def add_parallel_options(parser):
    """--jobs, --backend and --scheduler, as every command that runs chunks takes them."""
    parser.add_argument("--jobs", type=int, default=None, metavar="N",
                        help=f"cores to use with loky: workers x Numba threads = N "
                             f"(default: all {available_cores()} available), e.g. --jobs 2")
    parser.add_argument("--backend", choices=BACKENDS, default="loky",
                        help="loky: processes on this machine (default); dask: a dask.distributed "
                             "cluster, needs --scheduler and `pip install 'rollover-sweeper[dask]'`")
    parser.add_argument("--scheduler", metavar="ADDRESS",
                        help="Dask scheduler address for --backend dask, e.g. tcp://10.0.0.5:8786")


def parse_overrides(items):
    """['name=value', ...] -> {name: float, or an option's choice name}; ValueError naming
    the bad item. Whether a name and a choice are valid is the model's to say."""
    overrides = {}
    for item in items:
        name, sep, value = item.partition("=")
        if not sep or not name.strip():
            raise ValueError(f"--set expects NAME=VALUE, got {item!r}")
        name, value = name.strip(), value.strip()
        try:
            overrides[name] = float(value)
        except ValueError:
            if not name.startswith("option_"):
                raise ValueError(f"--set {name}: {value!r} is not a number") from None
            overrides[name] = value  # a choice by name, e.g. option_tire_shape=disc
    return overrides
