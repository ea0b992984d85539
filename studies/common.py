"""Helpers shared by the studies: grids from the command line, maneuvers by name or file, output folders."""

import itertools
import json
import os
from pathlib import Path

import numpy as np
import pandas as pd

from kernels.models import DEFAULT_MODEL
from sweeper.analysis.search import Configuration
from sweeper.model.maneuvers import load_plan, resolve_plan
from sweeper.model.thesis_vehicle import thesis_defaults
from sweeper.model.vehicle import parameter_names

THESIS_CG_HEIGHT_ABOVE_AXLE_IN = -thesis_defaults()["cg_z_in"]  # z points down: G above the axles
THESIS_TIRE_STIFFNESS_LBF_PER_IN = thesis_defaults()["tire_stiffness_lbf_per_in"]

THESIS_STATEMENTS = {
    "lane_change": {"safe_rpm": 430.0, "overturned_rpm": 510.0, "source": "5.4.2"},
    "jturn": {"safe_rpm": 415.0, "overturned_rpm": 530.0, "source": "5.4.3"},
}
"""Commanded axle speeds the thesis states for the thesis vehicle in the listing's plans: the
maneuver was safe (no tire left the ground, Fig 5.13) at ``safe_rpm`` and overturned at
``overturned_rpm`` (Chapter 5, sections in ``source``)."""


def parse_values(text, option=""):
    """'0:20:2.5' (start:stop:step, stop included) or '5,10,20' -> tuple of floats.

    Raises ValueError, one line starting with ``option`` (e.g. "--cg-heights") if given.
    """
    prefix = f"{option}: " if option else ""
    text = text.strip()
    try:
        if ":" in text:
            start, stop, step = (float(v) for v in text.split(":"))
            if not step > 0 or stop < start:
                raise ValueError(f"{prefix}'start:stop:step' needs step > 0 and stop >= start, got {text!r}")
            count = int(np.floor((stop - start) / step + 1e-9)) + 1
            return tuple(float(v) for v in np.round(start + step * np.arange(count), 12))
        values = tuple(float(v) for v in text.split(",") if v.strip())
    except ValueError as err:
        if str(err).startswith(prefix + "'start"):
            raise
        raise ValueError(f"{prefix}expected 'start:stop:step' or a comma list of numbers, got {text!r}") from None
    if not values:
        raise ValueError(f"{prefix}no values in {text!r}")
    return values


def parse_assignment(text, option, models=(DEFAULT_MODEL,)):
    """'name=value' or 'name=v1,v2' (for sweeps) -> (name, text after '=').

    ``name`` must be a parameter of every model in ``models`` (the variants it will be run with).
    """
    name, sep, value = text.partition("=")
    if not sep or not name.strip():
        raise ValueError(f"{option} expects NAME=VALUE, got {text!r}")
    name = name.strip()
    valid = [n for n in parameter_names(models[0]) if all(n in parameter_names(m) for m in models[1:])]
    if name not in valid:
        raise ValueError(f"{option}: unknown parameter {name!r} (models {', '.join(models)}); "
                         f"valid names: {', '.join(valid)}")
    return name, value


def resolve_maneuver(text):
    """A plan name (see ``sweeper.plan_names()``) or a path to a TOML/CSV plan file -> its Plan."""
    if text.lower().endswith((".toml", ".csv")):
        return load_plan(text)
    try:
        return resolve_plan(text)
    except ValueError as err:
        raise ValueError(f"{err}; or give a .toml/.csv plan file") from None


def maneuver_label(maneuver):
    return maneuver.name if hasattr(maneuver, "name") else str(maneuver)


def grid_configurations(maneuvers, grid, fixed=None):
    """Every maneuver x every combination of the grid's values (dict name -> values), plus ``fixed``."""
    names = list(grid)
    configurations = []
    for maneuver in maneuvers:
        for values in itertools.product(*(grid[name] for name in names)):
            overrides = dict(fixed or {})
            overrides.update(zip(names, (float(v) for v in values)))
            configurations.append(Configuration(maneuver, overrides))
    return configurations


MANIFEST = "_study.json"
"""A study's record in its output folder: which study wrote which files, with its provenance.
(The leading underscore keeps ``pandas.read_parquet(folder)`` from reading it.)"""


class StudyFolder:
    """A study's output folder: refuses files the study did not write, replaces its own.

    Opening it checks the folder, writing nothing: every file in it must be one the
    same study listed in the folder's ``_study.json`` on an earlier run, else ValueError
    naming a stranger (a sweep's parts, a PNG of someone else's, another study's
    outputs); a path that is a file, or under one, is refused too. The first
    ``path(name)`` creates the folder if missing, deletes those earlier outputs (so a
    rerun leaves no stale file; a run that fails before writing anything keeps them)
    and starts a new ``_study.json``. Each ``path(name)`` lists its file there before
    it is written, so a run that stops half-way still knows its own files next time.

    ``folder(name)`` claims a subfolder whose files another layer writes and checks (an
    uncertainty study's folder, which resumes): listed as the study's in ``_study.json``
    before anything is written there, its files are neither strangers nor deleted on a
    rerun (that layer refuses or replaces them by its own rules).
    """

    def __init__(self, path, study, record):
        self.root = Path(path)
        self.study = study
        self.record = record
        self.files = []
        self.folders = []
        if self.root.exists() and not self.root.is_dir():
            raise ValueError(f"--out {str(self.root)!r} is a file, not a folder")
        ancestor = next((p for p in self.root.absolute().parents if p.exists()), None)
        if not self.root.exists() and ancestor is not None and not ancestor.is_dir():
            raise ValueError(f"--out {str(self.root)!r}: cannot create the folder: {str(ancestor)!r} is a file")
        self._earlier = self._earlier_outputs() if self.root.is_dir() else []
        self._started = False

    def _start(self):
        try:
            self.root.mkdir(parents=True, exist_ok=True)
        except OSError as err:
            raise ValueError(f"--out {str(self.root)!r}: cannot create the folder: {err.strerror}") from None
        for name in self._earlier:
            (self.root / name).unlink(missing_ok=True)
        for folder in sorted({(self.root / name).parent for name in self._earlier}, reverse=True):
            if folder != self.root and folder.is_dir() and not any(folder.iterdir()):
                folder.rmdir()
        self._started = True

    def _earlier_outputs(self):
        manifest = self.root / MANIFEST
        ours = {manifest, self.root / f".{MANIFEST}.tmp"}
        present = sorted(str(p.relative_to(self.root)) for p in self.root.rglob("*")
                         if not p.is_dir() and p not in ours)
        earlier = {}
        if manifest.is_file():
            try:
                earlier = json.loads(manifest.read_text())
            except (OSError, ValueError):
                raise ValueError(f"--out {str(self.root)!r}: {MANIFEST} is unreadable; "
                                 f"choose an empty or new folder") from None
            if earlier.get("study") != self.study:
                raise ValueError(f"--out {str(self.root)!r} holds the outputs of {earlier.get('study')!r}, "
                                 f"not {self.study!r}; choose an empty or new folder")
        elif manifest.exists():
            raise ValueError(f"--out {str(self.root)!r}: {MANIFEST} is not a file")
        own = set(earlier.get("files", []))
        folders = set(earlier.get("folders", []))
        strangers = [name for name in present if name not in own and Path(name).parts[0] not in folders]
        if strangers:
            more = f" and {len(strangers) - 1} more" if len(strangers) > 1 else ""
            raise ValueError(f"--out {str(self.root)!r} holds {strangers[0]!r}{more}, which {self.study} "
                             f"did not write; choose an empty or new folder")
        inside = self.root.resolve()
        return sorted(name for name in own if inside in (self.root / name).resolve().parents)

    def _write_manifest(self):
        folders = {"folders": self.folders} if self.folders else {}
        text = json.dumps({"study": self.study, "files": self.files, **folders, "provenance": self.record},
                          indent=1)
        temporary = self.root / f".{MANIFEST}.tmp"
        temporary.write_text(text + "\n")
        os.replace(temporary, self.root / MANIFEST)

    def path(self, name):
        """The path of output ``name`` (relative, e.g. "figures/a.png"), listed as this study's."""
        if not self._started:
            self._start()
        target = self.root / name
        target.parent.mkdir(parents=True, exist_ok=True)
        if name not in self.files:
            self.files.append(name)
            self._write_manifest()
        return target


    def folder(self, name):
        """The path of subfolder ``name`` (one level, e.g. "monte_carlo"), listed as this study's;
        what is in it is left to the layer writing it."""
        if Path(name).name != name or name in ("", ".", ".."):
            raise ValueError(f"a study's subfolder is one name, got {name!r}")
        if not self._started:
            self._start()
        if name not in self.folders:
            self.folders.append(name)
            self._write_manifest()
        return self.root / name


def format_rpm(value):
    """An rpm value for a table: whole rpm, '-' for a null."""
    return "-" if pd.isna(value) else f"{float(value):.0f}"
