"""The canonical rollout table of a spec: every rollout checked, ordered, numbered, hashed.

Canonical order
---------------
A rollout is identified by its inputs: maneuver, exit mode, peak throttle and the
resolved value of every kernel parameter. The grid's rollouts come first, then the
explicit rows; within each, rollouts are sorted by (maneuver name, exit mode in the
order never/liftoff/overturn, peak_throttle, then each parameter in
the model variant's ``param_names`` order), numbers compared by value with -0.0 before
0.0. ``rollout_id`` is the position in this order. Reordering the rows of a table, the
values of a grid axis or the keys of a spec therefore changes nothing: the same
rollouts get the same ids and the results table is identical, bit for bit.

For a grid the sorted order is the Cartesian product of the sorted axes, so its rows
are generated chunk by chunk and never held in memory at once.

The table's ``digest`` (SHA-256) hashes the settings that change results (model
variant, integrator, dt_s, overturn_roll_deg, the heightfield if there is one), the
plans used, and every rollout's inputs in canonical order: it is the spec's identity
for resuming a sweep. A spec's ``[terrain]`` sets the terrain parameters of every
rollout (grid axes and rows may override them), so a terrain is hashed as parameters.
"""

import hashlib
import itertools
import json
from dataclasses import dataclass

import numpy as np
import pandas as pd

from kernels.layout import EXIT_MODES
from kernels.models import variant

from ..model.maneuvers import plan_names, resolve_plan
from ..model.rollout import PackedBatch, plan_arrays, resolve_integrator
from ..model.terrain import resolve_terrain
from ..model.vehicle import PARAMETER_ALIASES, parameter_names, parameter_set_by, vehicle_parameters
from .spec import ROLLOUT_FIELDS, check_peak_throttle, finite_number, same_plan

DIGEST_FORMAT = "rollover-sweeper-rollouts/1"
_DIGEST_BLOCK = 65536  # rollouts hashed per step; part of the digest's definition


def order_key(values):
    """int64 keys that sort like the float64 ``values`` (total order, -0.0 before 0.0)."""
    bits = np.ascontiguousarray(values, dtype=np.float64).view(np.int64)
    return bits ^ ((bits >> 63) & np.int64(0x7FFFFFFFFFFFFFFF))


@dataclass
class RolloutInputs:
    """Inputs of consecutive rollouts ``first .. first + len - 1`` in canonical order."""

    first: int
    maneuver_code: np.ndarray  # index into RolloutTable.plan_names
    exit_code: np.ndarray  # index into kernels.layout.EXIT_MODES
    peak_throttle: np.ndarray
    params: np.ndarray  # (n, len(param_names)), the model variant's param_names order

    def __len__(self):
        return self.params.shape[0]


class RolloutTable:
    """Every rollout of a spec, validated, in canonical order (see the module docstring).

    Build it with ``rollout_table(spec)``; ``inputs(first, stop)`` gives any range of
    rollouts and ``packed(inputs)`` their kernel arrays.
    """

    def __init__(self, plans, blocks, dt_s, overturn_roll_deg, model="thesis", integrator="euler",
                 heightfield=None):
        self.plan_names = tuple(sorted(plans))
        self.plans = {name: plans[name] for name in self.plan_names}
        self.blocks = tuple(blocks)
        self.dt_s = float(dt_s)
        self.overturn_roll_deg = float(overturn_roll_deg)
        self.model = model
        self.integrator = integrator
        self.heightfield = heightfield
        self.param_names = variant(model).param_names
        self._offsets = np.cumsum([0] + [len(b) for b in self.blocks])
        self.n_rollouts = int(self._offsets[-1])
        self._plan_arrays = plan_arrays([self.plans[n] for n in self.plan_names])
        self.digest = self._compute_digest()

    def inputs(self, first, stop):
        """RolloutInputs of rollouts ``first`` to ``stop - 1``."""
        if not 0 <= first < stop <= self.n_rollouts:
            raise IndexError(f"rollouts {first}..{stop - 1} outside 0..{self.n_rollouts - 1}")
        pieces = []
        for block, offset in zip(self.blocks, self._offsets):
            lo, hi = max(first, offset), min(stop, offset + len(block))
            if lo < hi:
                pieces.append(block.inputs(lo - offset, hi - offset))
        return RolloutInputs(
            first,
            *(np.concatenate([getattr(p, name) for p in pieces])
              for name in ("maneuver_code", "exit_code", "peak_throttle", "params")))

    def packed(self, inputs):
        """Kernel arrays (a PackedBatch) for ``inputs``, as ``sweeper.pack`` makes them."""
        times, left, right, rows = self._plan_arrays
        code = inputs.maneuver_code
        return PackedBatch(np.ascontiguousarray(inputs.params), times[code], left[code], right[code],
                           rows[code], inputs.peak_throttle.copy(), inputs.exit_code.astype(np.int64),
                           model=self.model, integrator=self.integrator, heightfield=self.heightfield)

    def _compute_digest(self):
        digest = hashlib.sha256()
        header = {
            "format": DIGEST_FORMAT,
            "dt_s": self.dt_s.hex(),
            "overturn_roll_deg": self.overturn_roll_deg.hex(),
            "model": self.model,
            "integrator": self.integrator,
            "n_rollouts": self.n_rollouts,
            "parameter_names": list(self.param_names),
            "exit_modes": list(EXIT_MODES),
            "plans": {name: [[float(v).hex() for v in column] for column in plan.as_arrays()]
                      for name, plan in self.plans.items()},
        }
        if self.heightfield is not None:  # absent otherwise: digests of earlier specs stay
            header["heightfield_sha256"] = self.heightfield.digest()
        digest.update(json.dumps(header, sort_keys=True).encode())
        for first in range(0, self.n_rollouts, _DIGEST_BLOCK):
            chunk = self.inputs(first, min(first + _DIGEST_BLOCK, self.n_rollouts))
            for array in (chunk.maneuver_code.astype("<i8"), chunk.exit_code.astype("<i8"),
                          chunk.peak_throttle.astype("<f8"), chunk.params.astype("<f8")):
                digest.update(np.ascontiguousarray(array).tobytes())
        return digest.hexdigest()


class GridBlock:
    """The Cartesian product of sorted axes, decoded from the rollout index on demand."""

    def __init__(self, axes, base_params, exit_code, param_index):
        self.param_index = param_index  # parameter name -> column of params
        self.axes = axes  # ((column, sorted values), ...) in canonical key order
        self.base_params = base_params
        self.exit_code = exit_code
        sizes = [len(values) for _, values in axes]
        self.strides = np.cumprod([1] + sizes[::-1])[:-1][::-1]
        self.sizes = sizes
        self.n = int(np.prod(sizes))

    def __len__(self):
        return self.n

    def inputs(self, start, stop):
        index = np.arange(start, stop, dtype=np.int64)
        n = index.size
        columns = {"maneuver": None, "exit_at": np.full(n, self.exit_code, dtype=np.int64),
                   "peak_throttle": None}
        params = np.tile(self.base_params, (n, 1))
        for (column, values), stride, size in zip(self.axes, self.strides, self.sizes):
            picked = values[(index // stride) % size]
            if column in self.param_index:
                params[:, self.param_index[column]] = picked
            else:
                columns[column] = picked
        return RolloutInputs(start, columns["maneuver"].astype(np.int64), columns["exit_at"],
                             columns["peak_throttle"].astype(np.float64), params)


class RowsBlock:
    """Explicit rollouts, sorted canonically; parameters not given keep the base values
    (the variant's defaults with the spec's terrain)."""

    def __init__(self, maneuver_code, exit_code, peak_throttle, columns, base_params):
        self.maneuver_code = maneuver_code
        self.exit_code = exit_code
        self.peak_throttle = peak_throttle
        self.columns = columns  # kernel parameter index -> resolved values
        self.base_params = base_params

    def __len__(self):
        return self.peak_throttle.size

    def inputs(self, start, stop):
        params = np.tile(self.base_params, (stop - start, 1))
        for index, values in self.columns.items():
            params[:, index] = values[start:stop]
        return RolloutInputs(start, self.maneuver_code[start:stop], self.exit_code[start:stop],
                             self.peak_throttle[start:stop], params)


def rollout_table(spec):
    """Check every rollout of ``spec`` and return its canonical RolloutTable.

    Raises ValueError, naming the axis or the row and the column, for an unknown name,
    a value out of physical range, an empty grid axis, a spec without rollouts, an
    unknown maneuver, a plan the time step does not fit, or a terrain the model
    variant cannot represent.
    """
    if not spec.grid and spec.n_rows == 0:
        if spec.tables:
            raise ValueError("the rollouts table is empty and there is no grid: nothing to run")
        raise ValueError("the spec defines no rollouts: give a [grid] and/or [rollouts]")
    plans = _Plans(spec.plans, spec.dt_s)
    vehicles = _Vehicles(spec.model, resolve_terrain(spec.terrain))
    default_exit = EXIT_MODES.index(spec.exit_at)
    raw_blocks = []
    if spec.grid:
        raw_blocks.append(("grid", _grid_axes(spec.grid, plans, vehicles)))
    tables = [(_rows_columns(frame, spec.table_name(k), _labeller(spec, k), plans, vehicles),
               _labeller(spec, k))
              for k, frame in enumerate(spec.tables) if len(frame)]
    if tables:
        raw_blocks.append(("rows", tables))
    used = plans.used()
    codes = {name: i for i, name in enumerate(sorted(used))}
    blocks = []
    for kind, content in raw_blocks:
        if kind == "grid":
            blocks.append(_grid_block(content, codes, vehicles, default_exit))
        else:
            blocks.append(_rows_block(content, codes, vehicles, default_exit))
    return RolloutTable(used, blocks, spec.dt_s, spec.overturn_roll_deg, spec.model,
                        resolve_integrator(spec.model, spec.integrator), vehicles.terrain.heightfield)


class _Vehicles:
    """The model variant's parameters as a spec sees them: names, the base values every
    rollout starts from (the variant's defaults with the spec's terrain), options by name."""

    FIXED_BY_TERRAIN = ("terrain_heightfield",)
    """Set by ``[terrain]`` alone: a heightfield lane needs the batch's grid."""

    def __init__(self, model, terrain):
        entry = variant(model)
        self.model = model
        self.terrain = terrain
        self.names = entry.param_names
        self.index = {name: i for i, name in enumerate(self.names)}
        self.options = {p.name: p for p in entry.parameters if p.choices}
        self.terrain_values = terrain.parameters(model)  # ValueError: the model cannot run it
        base = vehicle_parameters(self.terrain_values, "[terrain]", model)
        self.base = np.array([base[name] for name in self.names])

    def keys(self):
        """Every name a grid axis or a table column may have."""
        return ROLLOUT_FIELDS + tuple(n for n in parameter_names(self.model) if n not in self.FIXED_BY_TERRAIN)

    def refuse_unknown(self, name, where):
        """ValueError unless ``name`` may be an axis or column; ``where`` ends the message's
        subject ("in the grid", "(a column of rows.csv)")."""
        if name in self.FIXED_BY_TERRAIN and name in self.index:
            raise ValueError(f"parameter {name!r} {where} is set by the spec's [terrain] "
                             f"(kind = \"heightfield\"), not per rollout")
        if name not in self.keys():
            model = "" if self.model == "thesis" else f" of model {self.model!r}"
            raise ValueError(f"unknown parameter {name!r} {where}; valid names{model}: "
                             f"{', '.join(self.keys())}")

    def check(self, overrides, where=""):
        """The full parameter set of one rollout (ValueError naming the field if unphysical)."""
        return vehicle_parameters({**self.terrain_values, **overrides}, where, self.model)

    def value(self, name, value, where=""):
        """A parameter's value as given (a number, or an option's choice by name) -> a number."""
        if name in self.options:
            return self.options[name].code_of(value, where)
        return value

    def column(self, name):
        """The kernel parameter a (parameter or alias) name sets."""
        return parameter_set_by(name)

    def resolve(self, name, value):
        """The kernel parameter value a (checked) parameter or alias value sets."""
        value = float(self.value(name, value))
        if name in PARAMETER_ALIASES:
            return PARAMETER_ALIASES[name][1](value)
        return value


class _Plans:
    """The plans a table's maneuver names resolve to: the spec's own first, then the named ones."""

    def __init__(self, spec_plans, dt_s):
        self.spec_plans = {plan.name: plan for plan in spec_plans}
        self.dt_s = dt_s
        self._used = {}
        for name, plan in self.spec_plans.items():
            if name in plan_names() and not same_plan(resolve_plan(name), plan):
                raise ValueError(f"plan {name!r} defined by the spec differs from the built-in maneuver "
                                 f"of that name; give it another name")

    def resolve(self, name, where):
        if not isinstance(name, str):
            raise ValueError(f"{where}: maneuver must be a plan name, got {name!r}")
        if name not in self._used:
            self._used[name] = resolve_plan(name, self.dt_s, where, self.spec_plans)
        return name

    def used(self):
        return dict(self._used)


def _check_alias_conflicts(names, where, vehicles):
    targets = {}
    for name in names:
        target = vehicles.column(name)
        if target in targets:
            raise ValueError(f"{where}: {targets[target]!r} and {name!r} both set {target!r}; give one")
        targets[target] = name


def _grid_axes(grid, plans, vehicles):
    """Check the grid's axes; return {kernel column or field: values (resolved, unsorted)}."""
    for key in grid:
        if key not in ROLLOUT_FIELDS:
            vehicles.refuse_unknown(key, "in the grid")
    for required in ("maneuver", "peak_throttle"):
        if required not in grid:
            raise ValueError(f"the grid needs a {required!r} axis")
    for key, values in grid.items():
        if len(values) == 0:
            raise ValueError(f"empty grid: axis {key!r} has no values")
    _check_alias_conflicts([k for k in grid if k not in ROLLOUT_FIELDS], "grid", vehicles)
    axes = {"maneuver": [plans.resolve(v, f"grid axis 'maneuver', entry {i}")
                         for i, v in enumerate(grid["maneuver"])]}
    if "exit_at" in grid:
        for i, mode in enumerate(grid["exit_at"]):
            if mode not in EXIT_MODES:
                raise ValueError(f"grid axis 'exit_at', entry {i}: must be one of "
                                 f"{', '.join(EXIT_MODES)}, got {mode!r}")
        axes["exit_at"] = list(grid["exit_at"])
    for i, value in enumerate(grid["peak_throttle"]):
        if not finite_number(value):
            raise ValueError(f"grid axis 'peak_throttle', entry {i}: must be a finite number, got {value!r}")
    axes["peak_throttle"] = [float(v) for v in grid["peak_throttle"]]
    check_peak_throttle(axes["peak_throttle"], lambda i: f"grid axis 'peak_throttle', entry {i}")
    param_axes = [k for k in grid if k not in ROLLOUT_FIELDS]
    values_of = {}
    for name in param_axes:
        values_of[name] = []
        for i, value in enumerate(grid[name]):
            where = f"grid axis {name!r}, entry {i}"
            if isinstance(value, bool):
                raise ValueError(f"parameter {name!r} must be a number, got {value!r} ({where})")
            values_of[name].append(vehicles.value(name, value, where))
    # every combination, since some ranges involve several parameters (the static tire sink)
    for point in itertools.product(*(list(enumerate(values_of[name])) for name in param_axes)):
        overrides = {name: value for name, (_, value) in zip(param_axes, point)}
        try:
            vehicles.check(overrides)
        except ValueError:
            if len(point) == 1:
                where = f"grid axis {param_axes[0]!r}, entry {point[0][0]}"
            else:
                where = "grid point " + ", ".join(f"{k}={grid[k][i]!r}" for k, (i, _) in zip(param_axes, point))
            vehicles.check(overrides, where)
            raise
    for name in param_axes:
        axes[vehicles.column(name)] = [vehicles.resolve(name, value) for value in values_of[name]]
    for name in grid:
        column = vehicles.column(name) if name not in ROLLOUT_FIELDS else name
        values = axes[column]
        keys = list(values) if name in ("maneuver", "exit_at") else order_key(values).tolist()
        seen = set()
        for value, key in zip(grid[name], keys):
            if key in seen:
                raise ValueError(f"grid axis {name!r} lists {value!r} twice")
            seen.add(key)
    return axes


def _grid_block(axes, codes, vehicles, default_exit):
    ordered = []
    for key in ("maneuver", "exit_at", "peak_throttle", *vehicles.names):
        if key not in axes:
            continue
        if key == "maneuver":
            values = np.sort(np.array([codes[name] for name in axes[key]], dtype=np.int64))
        elif key == "exit_at":
            values = np.sort(np.array([EXIT_MODES.index(m) for m in axes[key]], dtype=np.int64))
        else:
            raw = np.array(axes[key], dtype=np.float64)
            values = raw[np.argsort(order_key(raw), kind="stable")]
        ordered.append((key, values))
    return GridBlock(tuple(ordered), vehicles.base, default_exit, vehicles.index)


def _labeller(spec, table):
    return lambda i: spec.row_label(table, int(i))


def _rows_columns(frame, table_name, label, plans, vehicles):
    """Check every row of a table; return its resolved columns (in the rows' order)."""
    for column in frame.columns:
        if column not in ROLLOUT_FIELDS:
            vehicles.refuse_unknown(column, f"(a column of {table_name})")
    for required in ("maneuver", "peak_throttle"):
        if required not in frame.columns:
            raise ValueError(f"{table_name} needs a {required!r} column")
    param_columns = [c for c in frame.columns if c not in ROLLOUT_FIELDS]
    _check_alias_conflicts(param_columns, table_name, vehicles)
    maneuver = frame["maneuver"].to_numpy(dtype=object)
    names, first_at, inverse = _unique(maneuver)
    for name, i in zip(names, first_at):
        plans.resolve(name, label(i))
    columns = {"maneuver": (names, inverse)}
    if "exit_at" in frame.columns:
        modes = frame["exit_at"].to_numpy(dtype=object)
        for mode, i in zip(*_unique(modes)[:2]):
            if mode not in EXIT_MODES:
                raise ValueError(f"{label(i)}, column 'exit_at': must be one of "
                                 f"{', '.join(EXIT_MODES)}, got {mode!r}")
        columns["exit_at"] = modes
    columns["peak_throttle"] = _numeric_column(frame, "peak_throttle", label)
    check_peak_throttle(columns["peak_throttle"], lambda i: f"{label(i)}, column 'peak_throttle'")
    numeric = {name: _numeric_column(frame, name, label, vehicles) for name in param_columns}
    if numeric:
        stacked = np.column_stack([order_key(numeric[name]) for name in param_columns])
        _, first_rows, inverse = np.unique(stacked, axis=0, return_index=True, return_inverse=True)
        inverse = inverse.reshape(-1)
        resolved = np.empty((first_rows.size, len(param_columns)))
        targets = [vehicles.column(name) for name in param_columns]
        for u, row in enumerate(first_rows):
            overrides = {name: numeric[name][row] for name in param_columns}
            params = vehicles.check(overrides, label(row))
            resolved[u] = [params[t] for t in targets]
        for j, target in enumerate(targets):
            columns[target] = resolved[inverse, j]
    return columns


def _unique(values):
    """Distinct values of an object array in first-seen order, their first rows, the inverse."""
    inverse, uniques = pd.factorize(pd.Series(values, dtype=object), use_na_sentinel=False)
    _, first_at = np.unique(inverse, return_index=True)
    return list(uniques), first_at, inverse


def _numeric_column(frame, name, label, vehicles=None):
    """A column as float64 (an option's choices by name as their codes); ValueError naming
    the row and column of a non-number, a non-finite value or an unknown choice."""
    series = frame[name]
    option = vehicles.options.get(name) if vehicles is not None else None
    if pd.api.types.is_numeric_dtype(series) and not pd.api.types.is_bool_dtype(series):
        values = out = series.to_numpy(dtype=np.float64)
    else:
        values = series.to_numpy(dtype=object)
        out = np.empty(len(values))
        for i, value in enumerate(values):
            if option is not None and isinstance(value, str):
                value = option.code_of(value, f"{label(i)}, column {name!r}")
            if isinstance(value, (bool, np.bool_)) or not isinstance(
                    value, (int, float, np.integer, np.floating)):
                raise ValueError(f"{label(i)}, column {name!r}: must be a number, got {value!r}")
            out[i] = value
    bad = ~np.isfinite(out)
    if bad.any():
        i = int(np.argmax(bad))
        hint = "; leave the column out to use the base value" if vehicles is not None else ""
        shown = values[i].item() if isinstance(values[i], np.generic) else values[i]
        raise ValueError(f"{label(i)}, column {name!r}: must be finite, got {shown!r}{hint}")
    return out


def _rows_block(labelled_tables, codes, vehicles, default_exit):
    """Merge the tables' resolved columns and sort them canonically into a RowsBlock.

    ValueError naming both rows if one rollout is given twice: its results would be
    two rows with one meaning, and a resume could not tell them apart.
    """
    tables = [columns for columns, _ in labelled_tables]
    maneuver, exit_code, peak = [], [], []
    for columns in tables:
        names, inverse = columns["maneuver"]
        maneuver.append(np.array([codes[name] for name in names], dtype=np.int64)[inverse])
        if "exit_at" in columns:
            modes, _, inverse = _unique(columns["exit_at"])
            exit_code.append(np.array([EXIT_MODES.index(m) for m in modes], dtype=np.int64)[inverse])
        else:
            exit_code.append(np.full(maneuver[-1].size, default_exit, dtype=np.int64))
        peak.append(columns["peak_throttle"])
    maneuver, exit_code, peak = (np.concatenate(c) for c in (maneuver, exit_code, peak))
    index, base = vehicles.index, vehicles.base
    touched = sorted({index[c] for columns in tables for c in columns if c in index})
    params = {i: np.concatenate([columns.get(vehicles.names[i], np.full(columns["peak_throttle"].size, base[i]))
                                 for columns in tables]) for i in touched}
    keys = [maneuver, exit_code, order_key(peak)] + [order_key(params[i]) for i in sorted(params)]
    order = np.lexsort(keys[::-1])
    _refuse_duplicates(np.column_stack(keys)[order], order, labelled_tables)
    return RowsBlock(maneuver[order], exit_code[order], peak[order],
                     {i: values[order] for i, values in params.items()}, base)


def _refuse_duplicates(sorted_keys, order, labelled_tables):
    """ValueError naming the first two rows (in canonical order) that are one rollout."""
    if sorted_keys.shape[0] < 2:
        return
    same = np.flatnonzero((sorted_keys[1:] == sorted_keys[:-1]).all(axis=1))
    if not same.size:
        return
    sizes = np.cumsum([0] + [columns["peak_throttle"].size for columns, _ in labelled_tables])

    def label(position):
        table = int(np.searchsorted(sizes, position, side="right")) - 1
        return labelled_tables[table][1](position - sizes[table])

    first, second = sorted(int(order[j]) for j in (same[0], same[0] + 1))
    raise ValueError(f"{label(first)} and {label(second)} are the same rollout (same maneuver, exit mode, "
                     f"peak throttle and parameters); give each rollout once")
