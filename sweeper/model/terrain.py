"""Terrain: the ground a rollout drives on, given apart from the vehicle.

A ``Terrain`` is one of

- ``flat``: the level ground at z = 0;
- ``plane``: grade and cross-slope (deg), so any ground normal, optionally a tilt
  table whose cross-slope grows at ``tilt_rate_deg_per_s``;
- ``planks``: a plane carrying up to four planks (bumps, kerbs), each with its height,
  width, edge radius, position along the path and angle to it (``Plank``);
- ``heightfield``: a regular grid of heights with bilinear interpolation
  (``Heightfield``, from a NumPy array, or a CSV or Parquet file of x_in, y_in,
  height_in rows), the whole ground.

Every kind has a friction scale (the terrain's friction relative to the pavement of the
thesis's coefficients). A terrain becomes per-vehicle parameters of the `physical`
variants (``terrain_*`` and ``ground_slope_deg``, see ``parameters``), so each of them
can be swept like any other parameter, and rollouts that set one explicitly override
the terrain's value. The `thesis` variant has the listing's ground only: flat, or its
own ramp (its parameter ``ground_slope_deg``, whose tire normal stays vertical); it
refuses every other terrain.
"""

import hashlib
import math
import tomllib
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from kernels.models.physical.layout import HEIGHTFIELD
from kernels.models.physical.parameters import N_PLANKS

KINDS = ("flat", "plane", "planks", "heightfield")
PLANE_KEYS = ("grade_deg", "cross_slope_deg", "tilt_rate_deg_per_s", "friction_scale")
PLANK_KEYS = ("height_in", "width_in", "edge_radius_in", "x_in", "angle_deg")


@dataclass(frozen=True)
class Plank:
    """A plank (a straight bump) across the plane: ``height_in`` above it, ``width_in``
    across it, its two top edges rounded by ``edge_radius_in``, its centre line crossing
    the x axis (the path at heading 0) at ``x_in`` at ``angle_deg`` to the crosswise
    direction (0: straight across the path)."""

    height_in: float
    width_in: float = 6.0
    edge_radius_in: float = 0.25
    x_in: float = 0.0
    angle_deg: float = 0.0


class Heightfield:
    """A regular grid of ground heights (in, up), bilinear between its nodes.

    ``heights_in[j, i]`` is the height at x = x0_in + i spacing_in, y = y0_in + j
    spacing_in (rows along y, columns along x; at least 2 x 2 nodes). Beyond the grid
    the ground keeps its edge's heights. Two heightfields are equal when their grids
    and spacings are. A heightfield does not change once made (its heights are read-only,
    its placement read-only properties), so its kernel grid and digest are computed once.
    """

    def __init__(self, heights_in, spacing_in, x0_in=0.0, y0_in=0.0, source="array"):
        heights = np.array(heights_in, dtype=np.float64)
        where = f" ({source})" if source != "array" else ""
        if heights.ndim != 2 or min(heights.shape) < 2:
            raise ValueError(f"heightfield 'heights_in' must be a 2-D grid of at least 2 x 2 nodes, "
                             f"got shape {heights.shape}{where}")
        if not np.isfinite(heights).all():
            j, i = np.argwhere(~np.isfinite(heights))[0]
            raise ValueError(f"heightfield 'heights_in' must be finite, got {float(heights[j, i])!r} at node "
                             f"(row {j}, column {i}){where}")
        for name, value in (("spacing_in", spacing_in), ("x0_in", x0_in), ("y0_in", y0_in)):
            if isinstance(value, bool) or not isinstance(value, (int, float, np.floating)) or not math.isfinite(value):
                raise ValueError(f"heightfield {name!r} must be a finite number, got {value!r}{where}")
        if not spacing_in > 0:
            raise ValueError(f"heightfield 'spacing_in' must be > 0 in, got {spacing_in!r}{where}")
        heights.setflags(write=False)
        self._heights_in = heights
        self._placement = (float(spacing_in), float(x0_in), float(y0_in))
        self._source = source
        self._grid = None
        self._digest = None

    heights_in = property(lambda self: self._heights_in, doc="heights (in, up), rows along y")
    spacing_in = property(lambda self: self._placement[0], doc="node spacing (in)")
    x0_in = property(lambda self: self._placement[1], doc="x of the first node (in)")
    y0_in = property(lambda self: self._placement[2], doc="y of the first node (in)")
    source = property(lambda self: self._source, doc="where the heights came from")

    @classmethod
    def from_file(cls, path):
        """Read a heightfield from a CSV or Parquet table with columns x_in, y_in, height_in:
        one row per node of a complete regular grid (equal spacing in x and y), sorted by
        y_in then x_in."""
        path = Path(path)
        if not path.is_file():
            raise ValueError(f"heightfield file {str(path)!r} does not exist")
        import pandas as pd
        try:
            table = pd.read_parquet(path) if path.suffix.lower() == ".parquet" else pd.read_csv(path, comment="#")
        except Exception as error:  # noqa: BLE001 - any reader's failure is the file's
            raise ValueError(f"heightfield file {str(path)!r}: cannot read it ({error})") from None
        missing = [c for c in ("x_in", "y_in", "height_in") if c not in table.columns]
        if missing:
            raise ValueError(f"heightfield file {str(path)!r}: needs columns x_in, y_in, height_in; "
                             f"missing {', '.join(missing)}")
        x, y, h = (table[c].to_numpy(dtype=np.float64) for c in ("x_in", "y_in", "height_in"))
        xs, ys = np.unique(x), np.unique(y)
        if xs.size < 2 or ys.size < 2 or xs.size * ys.size != len(table):
            raise ValueError(f"heightfield file {str(path)!r}: its {len(table)} rows are not a complete "
                             f"grid of {xs.size} x values by {ys.size} y values")
        expected_x, expected_y = np.tile(xs, ys.size), np.repeat(ys, xs.size)
        if not (np.array_equal(x, expected_x) and np.array_equal(y, expected_y)):
            row = int(np.flatnonzero((x != expected_x) | (y != expected_y))[0])
            raise ValueError(f"heightfield file {str(path)!r}: rows must be sorted by y_in, then x_in "
                             f"(row {row + 2} is out of order)")
        spacing = xs[1] - xs[0]
        for axis, values in (("x_in", xs), ("y_in", ys)):
            if not np.allclose(np.diff(values), spacing, rtol=1e-9, atol=0):
                raise ValueError(f"heightfield file {str(path)!r}: column {axis!r} must be equally spaced, "
                                 f"{spacing:g} in as x_in's first step")
        return cls(h.reshape(ys.size, xs.size), float(spacing), float(xs[0]), float(ys[0]), str(path))

    def grid(self):
        """The heightfield as the kernel takes it (``HEIGHTFIELD`` header, then the heights):
        a copy of the one computed the first time."""
        if self._grid is None:
            grid = self._kernel_grid()
            grid.setflags(write=False)
            self._grid = grid
        return self._grid.copy()

    def _kernel_grid(self):
        n_y, n_x = self.heights_in.shape
        header = np.zeros(len(HEIGHTFIELD))
        header[HEIGHTFIELD.n_x] = n_x
        header[HEIGHTFIELD.n_y] = n_y
        header[HEIGHTFIELD.x0_in] = self.x0_in
        header[HEIGHTFIELD.y0_in] = self.y0_in
        header[HEIGHTFIELD.spacing_in] = self.spacing_in
        header[HEIGHTFIELD.inv_spacing_per_in] = 1.0 / self.spacing_in
        header[HEIGHTFIELD.max_height_in] = self.heights_in.max()
        header[HEIGHTFIELD.tread_axle_z_limit] = self.tread_axle_z_limit()
        return np.concatenate([header, self.heights_in.ravel()])

    def tread_axle_z_limit(self):
        """A bound below which an axle's vertical part |u_z| (u a unit vector) leaves it
        parallel to no normal of the grid, so a tire on that axle has a tread direction
        u x n everywhere on it: cos(alpha + 0.01 rad), alpha the steepest slope angle the
        bilinear grid has (its gradient is at most the largest node-to-node rises along x
        and along y, over the spacing)."""
        heights = self.heights_in
        rise_x = np.abs(np.diff(heights, axis=1)).max()
        rise_y = np.abs(np.diff(heights, axis=0)).max()
        steepest = math.atan(math.hypot(rise_x, rise_y) / self.spacing_in)
        return math.cos(min(steepest + 0.01, 0.5 * math.pi))

    def digest(self):
        """SHA-256 of the grid and its placement: the heightfield's identity (without the
        values the kernel derives from them, so it is the same as before they were added)."""
        if self._digest is None:
            self.grid()
            grid = np.delete(self._grid, HEIGHTFIELD.tread_axle_z_limit)
            self._digest = hashlib.sha256(grid.tobytes()).hexdigest()
        return self._digest

    def __eq__(self, other):
        return isinstance(other, Heightfield) and self.digest() == other.digest()

    def __hash__(self):
        return hash(self.digest())

    def __repr__(self):
        n_y, n_x = self.heights_in.shape
        return (f"Heightfield({n_x} x {n_y} nodes, {self.spacing_in:g} in apart, from "
                f"({self.x0_in:g}, {self.y0_in:g}) in, {self.source})")


@dataclass(frozen=True)
class Terrain:
    """The ground of a rollout (see the module docstring). Angles in degrees."""

    kind: str = "flat"
    grade_deg: float = 0.0
    cross_slope_deg: float = 0.0
    tilt_rate_deg_per_s: float = 0.0
    friction_scale: float = 1.0
    planks: tuple = field(default_factory=tuple)
    heightfield: Heightfield = None

    def __post_init__(self):
        check_terrain(self)

    def parameters(self, model):
        """The terrain as parameter values of ``model`` ({name: value}); ValueError, in one
        line, if the model cannot represent it."""
        if model == "thesis":
            if self != Terrain():
                raise ValueError(
                    f"model 'thesis' has the listing's ground only (flat, or its ramp: the parameter "
                    f"ground_slope_deg, with a vertical tire normal); terrain {self.describe()!r} "
                    f"needs model 'physical'")
            return {}
        values = {"ground_slope_deg": self.grade_deg, "terrain_cross_slope_deg": self.cross_slope_deg,
                  "terrain_tilt_rate_deg_per_s": self.tilt_rate_deg_per_s,
                  "terrain_friction_scale": self.friction_scale,
                  "terrain_heightfield": 1.0 if self.heightfield is not None else 0.0}
        for i, plank in enumerate(self.planks, start=1):
            for key in PLANK_KEYS:
                values[f"terrain_plank{i}_{key}"] = float(getattr(plank, key))
        return values

    def describe(self):
        """One line naming the terrain, with units."""
        if self.kind == "heightfield":
            friction = f", friction x{self.friction_scale:g}" if self.friction_scale != 1.0 else ""
            return f"heightfield ({self.heightfield!r}{friction})"
        parts = [] if self.kind == "flat" else [f"grade {self.grade_deg:g} deg",
                                                 f"cross-slope {self.cross_slope_deg:g} deg"]
        if self.tilt_rate_deg_per_s:
            parts.append(f"tilting {self.tilt_rate_deg_per_s:g} deg/s")
        if self.friction_scale != 1.0:
            parts.append(f"friction x{self.friction_scale:g}")
        for i, p in enumerate(self.planks, start=1):
            parts.append(f"plank {i}: {p.height_in:g} in high, {p.width_in:g} in wide, edges r "
                         f"{p.edge_radius_in:g} in, at x = {p.x_in:g} in, {p.angle_deg:g} deg")
        return f"{self.kind} ({', '.join(parts)})" if parts else self.kind

    def to_dict(self):
        """The terrain as a TOML-able table (``terrain_from_dict`` reads it back)."""
        table = {"kind": self.kind, **{key: getattr(self, key) for key in PLANE_KEYS}}
        if self.heightfield is not None:
            table["heightfield"] = {"source": self.heightfield.source, "spacing_in": self.heightfield.spacing_in,
                                    "x0_in": self.heightfield.x0_in, "y0_in": self.heightfield.y0_in,
                                    "shape": list(self.heightfield.heights_in.shape),
                                    "sha256": self.heightfield.digest()}
        if self.planks:
            table["planks"] = [{key: getattr(p, key) for key in PLANK_KEYS} for p in self.planks]
        return table


def _number(value, name, where):
    if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value):
        raise ValueError(f"terrain field {name!r} must be a finite number, got {value!r}{where}")
    return float(value)


def check_terrain(terrain):
    """Raise ValueError, naming the field, unless the terrain is one this project can run."""
    if terrain.kind not in KINDS:
        raise ValueError(f"terrain field 'kind' must be one of {', '.join(KINDS)}, got {terrain.kind!r}")
    if (terrain.kind == "heightfield") != (terrain.heightfield is not None):
        raise ValueError("terrain field 'heightfield' (a Heightfield) goes with kind 'heightfield', "
                         "and only with it")
    if terrain.kind == "heightfield" and (terrain.grade_deg, terrain.cross_slope_deg,
                                          terrain.tilt_rate_deg_per_s) != (0.0, 0.0, 0.0):
        raise ValueError("terrain 'heightfield' is the whole ground: no grade, cross-slope or tilt")
    for key in PLANE_KEYS:
        _number(getattr(terrain, key), key, "")
    for key in ("grade_deg", "cross_slope_deg"):
        if not abs(getattr(terrain, key)) < 90.0:
            raise ValueError(f"terrain field {key!r} must be in (-90, 90) deg, got {getattr(terrain, key)!r}")
    if terrain.friction_scale < 0:
        raise ValueError(f"terrain field 'friction_scale' must be >= 0, got {terrain.friction_scale!r}")
    if terrain.kind == "flat" and (terrain.grade_deg, terrain.cross_slope_deg, terrain.tilt_rate_deg_per_s) != (
            0.0, 0.0, 0.0):
        raise ValueError("terrain 'flat' has no grade, cross-slope or tilt: use kind 'plane'")
    if terrain.kind != "planks" and terrain.planks:
        raise ValueError(f"terrain {terrain.kind!r} has no planks: use kind 'planks'")
    if terrain.kind == "planks" and not 1 <= len(terrain.planks) <= N_PLANKS:
        raise ValueError(f"terrain 'planks' needs 1 to {N_PLANKS} planks, got {len(terrain.planks)}")
    for i, plank in enumerate(terrain.planks, start=1):
        if not isinstance(plank, Plank):
            raise ValueError(f"terrain plank {i} must be a Plank, got {plank!r}")
        for key in PLANK_KEYS:
            _number(getattr(plank, key), f"planks[{i}].{key}", "")
        if not plank.height_in > 0:
            raise ValueError(f"terrain field 'planks[{i}].height_in' must be > 0 in, got {plank.height_in!r}")
        if not plank.width_in > 0:
            raise ValueError(f"terrain field 'planks[{i}].width_in' must be > 0 in, got {plank.width_in!r}")
        if not 0 <= plank.edge_radius_in <= min(plank.height_in, 0.5 * plank.width_in):
            raise ValueError(f"terrain field 'planks[{i}].edge_radius_in' must be in [0, min(height, "
                             f"width / 2)] = [0, {min(plank.height_in, 0.5 * plank.width_in):g}] in, got "
                             f"{plank.edge_radius_in!r}")
        if not abs(plank.angle_deg) < 90.0:
            raise ValueError(f"terrain field 'planks[{i}].angle_deg' must be in (-90, 90) deg, got "
                             f"{plank.angle_deg!r}")


FLAT = Terrain()


def terrain_from_dict(table, where="terrain", base_dir=None):
    """A Terrain from a mapping (a spec's [terrain] table, a TOML file's): ``kind``, the
    plane's fields, for planks a list ``planks`` of tables with ``PLANK_KEYS``, for a
    heightfield its ``file`` (CSV or Parquet, see ``Heightfield.from_file``; relative
    to ``base_dir``)."""
    if not isinstance(table, dict):
        raise ValueError(f"{where} must be a table, got {table!r}")
    unknown = sorted(set(table) - {"kind", "planks", "file", *PLANE_KEYS})
    if unknown:
        raise ValueError(f"{where}: unknown field {unknown[0]!r}; fields: kind, "
                         f"{', '.join(PLANE_KEYS)}, planks, file")
    heightfield = None
    if "file" in table:
        if table.get("kind", "heightfield") != "heightfield":
            raise ValueError(f"{where}: field 'file' is a heightfield's; kind is {table['kind']!r}")
        if not isinstance(table["file"], str):
            raise ValueError(f"{where}: field 'file' must be a path, got {table['file']!r}")
        path = Path(table["file"])
        heightfield = Heightfield.from_file(path if base_dir is None or path.is_absolute() else Path(base_dir) / path)
    planks = []
    for i, entry in enumerate(table.get("planks", ()), start=1):
        if not isinstance(entry, dict):
            raise ValueError(f"{where}: planks[{i}] must be a table, got {entry!r}")
        bad = sorted(set(entry) - set(PLANK_KEYS))
        if bad:
            raise ValueError(f"{where}: unknown field 'planks[{i}].{bad[0]}'; fields: {', '.join(PLANK_KEYS)}")
        if "height_in" not in entry:
            raise ValueError(f"{where}: planks[{i}] needs 'height_in'")
        planks.append(Plank(**{key: _number(value, f"planks[{i}].{key}", f" ({where})")
                               for key, value in entry.items()}))
    values = {key: _number(table[key], key, f" ({where})") for key in PLANE_KEYS if key in table}
    kind = table.get("kind", "heightfield" if heightfield is not None else "planks" if planks else "flat")
    try:
        return Terrain(kind=kind, planks=tuple(planks), heightfield=heightfield, **values)
    except ValueError as error:
        raise ValueError(f"{error} ({where})") from None


def parse_terrain(text):
    """A Terrain from the CLI's ``--terrain``: a TOML file (its [terrain] table, or the
    file itself), or ``KIND[,KEY=VALUE...]`` with a plane's fields, for a single plank
    its fields (``planks,height_in=1,x_in=300``), for a heightfield its file
    (``heightfield,file=ground.csv``)."""
    path = Path(text)
    if text.endswith(".toml"):
        if not path.is_file():
            raise ValueError(f"terrain file {text!r} does not exist")
        with open(path, "rb") as stream:
            try:
                document = tomllib.load(stream)
            except tomllib.TOMLDecodeError as error:
                raise ValueError(f"terrain file {text!r}: {error}") from None
        return terrain_from_dict(document.get("terrain", document), f"terrain file {text!r}", path.parent)
    kind, *pairs = text.split(",")
    plane, plank, extra = {}, {}, {}
    for pair in pairs:
        key, sep, value = pair.partition("=")
        key = key.strip()
        if not sep:
            raise ValueError(f"--terrain: expected KEY=VALUE, got {pair!r}")
        if key == "file":
            extra["file"] = value.strip()
            continue
        try:
            number = float(value)
        except ValueError:
            raise ValueError(f"--terrain: {key} must be a number, got {value!r}") from None
        if key in PLANE_KEYS:
            plane[key] = number
        elif key in PLANK_KEYS:
            plank[key] = number
        else:
            raise ValueError(f"--terrain: unknown field {key!r}; fields: "
                             f"{', '.join(PLANE_KEYS + PLANK_KEYS + ('file',))}")
    table = {"kind": kind.strip(), **plane, **extra}
    if plank:
        table["planks"] = [plank]
    return terrain_from_dict(table, "--terrain")


def resolve_terrain(terrain):
    """A Terrain from None (flat), a Terrain, a mapping or a CLI-style string."""
    if terrain is None:
        return FLAT
    if isinstance(terrain, Terrain):
        return terrain
    if isinstance(terrain, dict):
        return terrain_from_dict(terrain)
    if isinstance(terrain, str):
        return parse_terrain(terrain)
    raise ValueError(f"terrain must be a Terrain, a table or a string, got {terrain!r}")
