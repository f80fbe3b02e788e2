"""The ground the robot walks on: a terrain spec parsed, and its geometry, the same for every
engine (docs/terrain.md).

Forms of ``SimConfig.terrain`` (``VALID_FORMS``):

* ``flat``: the plane z = 0 (every engine's default world, unchanged);
* ``rough:H``: a seeded random heightfield whose heights span exactly [0, H] metres: white
  noise from ``numpy.random.default_rng(terrain_seed)``, smoothed by a Gaussian to the
  correlation length ``ROUGH_CORRELATION`` (docs/deviations.md, "Rough ground"), sampled
  every ``ROUGH_SPACING``;
* ``slope:DEG``: the plane rising along the walking direction +x by DEG degrees (negative:
  downhill), exact in both engines (a tilted plane, not samples);
* ``steps:H@D``: a staircase rising by H metres every D metres along +x, its first edge
  ``STEPS_START`` ahead of the body centre, beyond the feet of the standing robot, so no step
  is under a foot at the start: boxes (``Ground.boxes``), exact vertical risers in both
  engines. (A heightfield would make each riser a ramp one sample wide, and its height range,
  the whole staircase, would put every link of the robot in contact tests all the time.)

A heightfield is the (ny, nx) array ``Heightfield.heights``: row j at y = y0 + j dy, column i
at x = x0 + i dx. Both engines are given this one array (PyBullet's GEOM_HEIGHTFIELD, MuJoCo's
``hfield``), so their grounds agree at every sample (tests/test_terrain.py casts rays on both).
The geometry is built once per (terrain, seed) and process (``ground``), never per step.
Pure: NumPy and SciPy, no engine.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from functools import lru_cache

import numpy as np

from hexagait.model import N_LEGS, Morphology

#: The terrain forms, for one-line errors (as ``model.damage.VALID_FORMS``).
VALID_FORMS = (
    "flat, rough:H (0 < H <= 0.05 m), slope:DEG (-45 <= DEG <= 45, uphill along +x), "
    "steps:H@D (0 < H <= 0.05 m, 0.04 <= D <= 2 m)"
)
KINDS = ("flat", "rough", "slope", "steps")
MAX_HEIGHT = 0.05  # m: a third of the body's standing height; higher is a wall, not ground
MAX_SLOPE = 45.0  # degrees: past 45 deg a foot needs a friction coefficient above 1
#: Shortest tread: two foot diameters (the foot is a 10 mm sphere), so a foot fits on a step.
MIN_TREAD = 0.04
MAX_TREAD = 2.0
#: Correlation length of rough ground (the e^-1 distance of its autocorrelation): three foot
#: radii. Shorter bumps the 20 mm foot bridges (it rests on two crests and never feels the
#: trough); much longer ones (a stride is about 0.14 m) are slopes. docs/deviations.md.
ROUGH_CORRELATION = 0.03
#: Sample spacing of rough ground: a third of the correlation length (the foot's radius); a
#: triangle between samples then departs from the smooth field by under 0.1 mm at 2 cm.
ROUGH_SPACING = 0.01
#: Depth of the boxes of a staircase below z = 0.
STEPS_BASE = 0.1
#: Rough ground lies on a floor this far below its lowest sample: a robot that walks off the
#: heightfield (a long run that turns) steps down onto flat ground instead of falling through.
FLOOR_BELOW = 0.001
#: The first step's edge, ahead of the body centre: beyond the reach of the standing robot's
#: front feet (pivot 0.134 m + coxa + femur + tibia = 0.385 m fully stretched).
STEPS_START = 0.45
#: The heightfield's extent (m): behind the start, ahead (20 MCs of the fastest reference gait
#: are under 4 m), to each side.
EXTENT_BACK = 1.5
EXTENT_AHEAD = 5.5
EXTENT_SIDE = 1.5


class TerrainError(ValueError):
    """A terrain spec that cannot be read; the message names the valid forms."""


def _error(spec: str, why: str) -> TerrainError:
    return TerrainError(f"terrain: {spec!r}: {why}; valid forms: {VALID_FORMS}")


@dataclass(frozen=True)
class Terrain:
    """A parsed terrain spec: ``kind`` and its numbers (``height`` m of rough ground or a
    step, ``angle`` degrees of a slope, ``tread`` m between step edges)."""

    kind: str = "flat"
    height: float = 0.0
    angle: float = 0.0
    tread: float = 0.0

    @property
    def flat(self) -> bool:
        return self.kind == "flat"

    @property
    def sampled(self) -> bool:
        """Built from height samples (a heightfield)."""
        return self.kind == "rough"

    @property
    def seeded(self) -> bool:
        """The seed changes the ground."""
        return self.kind == "rough"


def _number(spec: str, text: str, what: str) -> float:
    try:
        value = float(text)
    except (TypeError, ValueError, OverflowError):
        raise _error(spec, f"{what} must be a number, got {text!r}") from None
    if not math.isfinite(value):
        raise _error(spec, f"{what} must be finite, got {text!r}")
    return value


def parse_terrain(spec: str) -> Terrain:
    """A terrain spec (``flat``, ``rough:H``, ``slope:DEG``, ``steps:H@D``) parsed and checked;
    a TerrainError (one line, naming the valid forms) otherwise."""
    text = str(spec).strip()
    kind, sep, rest = text.partition(":")
    kind = kind.strip().lower()
    if kind not in KINDS:
        raise _error(text, f"unknown kind {kind!r}")
    if kind == "flat":
        if sep:
            raise _error(text, "flat takes no value")
        return Terrain()
    if not sep or not rest.strip():
        raise _error(text, f"{kind} needs a value")
    if kind == "rough":
        h = _number(text, rest, "H")
        if not 0 < h <= MAX_HEIGHT:
            raise _error(text, f"H must be in (0, {MAX_HEIGHT:g}] m, got {h:g}")
        return Terrain("rough", height=h)
    if kind == "slope":
        deg = _number(text, rest, "DEG")
        if not -MAX_SLOPE <= deg <= MAX_SLOPE:
            raise _error(text, f"DEG must be in [-{MAX_SLOPE:g}, {MAX_SLOPE:g}], got {deg:g}")
        return Terrain("slope", angle=deg)
    h_text, at, d_text = rest.partition("@")
    if not at:
        raise _error(text, "steps needs H@D (height @ tread, in metres)")
    h = _number(text, h_text, "H")
    d = _number(text, d_text, "D")
    if not 0 < h <= MAX_HEIGHT:
        raise _error(text, f"H must be in (0, {MAX_HEIGHT:g}] m, got {h:g}")
    if not MIN_TREAD <= d <= MAX_TREAD:
        raise _error(text, f"D must be in [{MIN_TREAD:g}, {MAX_TREAD:g}] m, got {d:g}")
    return Terrain("steps", height=h, tread=d)


@dataclass(frozen=True, eq=False)
class Heightfield:
    """Heights (ny, nx) in metres on a regular grid: column i at x = x0 + i dx, row j at
    y = y0 + j dy."""

    heights: np.ndarray
    x0: float
    y0: float
    dx: float
    dy: float

    @property
    def nx(self) -> int:
        return int(self.heights.shape[1])

    @property
    def ny(self) -> int:
        return int(self.heights.shape[0])

    @property
    def half_size(self) -> tuple[float, float]:
        """Half its extent along x and y (MuJoCo's hfield radii)."""
        return (self.nx - 1) * self.dx / 2, (self.ny - 1) * self.dy / 2

    @property
    def centre(self) -> tuple[float, float]:
        rx, ry = self.half_size
        return self.x0 + rx, self.y0 + ry

    @property
    def low(self) -> float:
        return float(self.heights.min())

    @property
    def high(self) -> float:
        return float(self.heights.max())

    def height_at(self, x: float | np.ndarray, y: float | np.ndarray) -> np.ndarray:
        """Bilinear interpolation of the samples (exact at the samples; within a cell the
        engines' two triangles may differ from it by a fraction of the cell's relief)."""
        fx = np.clip((np.asarray(x, float) - self.x0) / self.dx, 0, self.nx - 1)
        fy = np.clip((np.asarray(y, float) - self.y0) / self.dy, 0, self.ny - 1)
        i = np.minimum(np.floor(fx).astype(int), self.nx - 2)
        j = np.minimum(np.floor(fy).astype(int), self.ny - 2)
        tx, ty = fx - i, fy - j
        h = self.heights
        return (
            h[j, i] * (1 - tx) * (1 - ty)
            + h[j, i + 1] * tx * (1 - ty)
            + h[j + 1, i] * (1 - tx) * ty
            + h[j + 1, i + 1] * tx * ty
        )

    def highest_within(self, radius: float) -> float:
        """The highest sample within ``radius`` of the origin (in x and y)."""
        xs = self.x0 + self.dx * np.arange(self.nx)
        ys = self.y0 + self.dy * np.arange(self.ny)
        near = (np.abs(ys)[:, None] <= radius) & (np.abs(xs)[None, :] <= radius)
        return float(self.heights[near].max()) if near.any() else 0.0


#: A box of a staircase: x from ``x_low`` to ``x_high``, across the whole width, its top at
#: ``top`` and its bottom at -STEPS_BASE (it stands on the floor, z = 0).
@dataclass(frozen=True)
class Box:
    x_low: float
    x_high: float
    top: float

    @property
    def centre(self) -> tuple[float, float, float]:
        return (self.x_low + self.x_high) / 2, 0.0, (self.top - STEPS_BASE) / 2

    @property
    def half_extents(self) -> tuple[float, float, float]:
        return (self.x_high - self.x_low) / 2, EXTENT_SIDE, (self.top + STEPS_BASE) / 2


@dataclass(frozen=True, eq=False)
class Ground:
    """A terrain's geometry: a heightfield (rough) or boxes (steps) on the horizontal plane
    z = ``floor``, or the plane through the origin with ``normal`` (flat, slope; ``floor``
    None)."""

    terrain: Terrain
    field: Heightfield | None = None
    boxes: tuple[Box, ...] = ()
    floor: float | None = None

    @property
    def slope(self) -> float:
        """The plane's inclination along +x in radians (0 for all but a slope)."""
        return math.radians(self.terrain.angle) if self.terrain.kind == "slope" else 0.0

    @property
    def normal(self) -> tuple[float, float, float]:
        """The plane's unit normal (flat and slope): z = x tan(slope)."""
        a = self.slope
        return (-math.sin(a), 0.0, math.cos(a))

    def height_at(self, x: float | np.ndarray, y: float | np.ndarray) -> np.ndarray:
        x, y = np.broadcast_arrays(np.asarray(x, float), np.asarray(y, float))
        if self.floor is None:
            return x * math.tan(self.slope)
        h = np.full(x.shape, self.floor)
        f = self.field
        if f is not None:
            rx, ry = f.half_size
            cx, cy = f.centre
            inside = (np.abs(x - cx) <= rx) & (np.abs(y - cy) <= ry)
            h = np.where(inside, f.height_at(x, y), h)
        for b in self.boxes:  # the highest box over (x, y): a riser belongs to its step
            inside = (x >= b.x_low) & (x <= b.x_high) & (np.abs(y) <= EXTENT_SIDE)
            h = np.where(inside, np.maximum(h, b.top), h)
        return h

    def start_pose(
        self, start_height: float, reach: float
    ) -> tuple[tuple[float, float, float], tuple[float, float, float, float]]:
        """The body's spawn position and (x, y, z, w) orientation: ``start_height`` above
        the ground under the robot. On a slope the robot stands square to it (pitched by the
        slope, ``start_height`` along the normal); on a heightfield level, above the highest
        sample within ``reach`` (the stretched legs' reach) of its centre."""
        if self.field is not None:
            return (0.0, 0.0, start_height + self.field.highest_within(reach)), (0, 0, 0, 1.0)
        if self.boxes:
            tops = [b.top for b in self.boxes if b.x_low <= reach and b.x_high >= -reach]
            return (0.0, 0.0, start_height + max(tops, default=0.0)), (0, 0, 0, 1.0)
        a = self.slope
        # pitched nose-up by a: a rotation of -a about y
        quat = (0.0, math.sin(-a / 2), 0.0, math.cos(-a / 2))
        return (0.0, 0.0, start_height / math.cos(a)), quat


def _grid(spacing: tuple[float, float]) -> tuple[np.ndarray, np.ndarray]:
    dx, dy = spacing
    nx = round((EXTENT_AHEAD + EXTENT_BACK) / dx) + 1
    ny = round(2 * EXTENT_SIDE / dy) + 1
    return -EXTENT_BACK + dx * np.arange(nx), -EXTENT_SIDE + dy * np.arange(ny)


def rough_heights(height: float, seed: int) -> np.ndarray:
    """Rough ground's samples: Gaussian-smoothed white noise from ``default_rng(seed)``,
    rescaled to span exactly [0, height]. The smoothing's sigma is half the correlation
    length (a Gaussian filter of sigma s gives the autocorrelation exp(-d^2 / (4 s^2)))."""
    from scipy.ndimage import gaussian_filter

    xs, ys = _grid((ROUGH_SPACING, ROUGH_SPACING))
    noise = np.random.default_rng(seed).standard_normal((len(ys), len(xs)))
    smooth = gaussian_filter(noise, sigma=ROUGH_CORRELATION / 2 / ROUGH_SPACING, mode="wrap")
    lo, hi = smooth.min(), smooth.max()
    return height * (smooth - lo) / (hi - lo)


def steps_boxes(height: float, tread: float) -> tuple[Box, ...]:
    """A staircase on the floor z = 0: a box per tread from STEPS_START on, each ``height``
    higher than the one before, the last one ending EXTENT_AHEAD ahead."""
    edges = STEPS_START + tread * np.arange(int(np.ceil((EXTENT_AHEAD - STEPS_START) / tread)))
    ends = [*edges[1:].tolist(), EXTENT_AHEAD]
    treads = zip(edges.tolist(), ends, strict=True)
    return tuple(Box(a, b, height * k) for k, (a, b) in enumerate(treads, 1))


def reach(morphology: Morphology) -> float:
    """How far from the body centre a foot can be: the farthest coxa pivot plus the
    stretched leg."""
    pivot = max(math.hypot(*morphology.pivot(leg)[:2]) for leg in range(N_LEGS))
    tibia = max(morphology.tibia_length(leg) for leg in range(N_LEGS))
    return pivot + morphology.coxa + morphology.femur + tibia


def spawn(
    spec: str, seed: int, start_height: float, morphology: Morphology
) -> tuple[tuple[float, float, float], tuple[float, float, float, float]]:
    """The body's spawn position and (x, y, z, w) orientation on terrain ``spec``
    (``Ground.start_pose``)."""
    return ground(spec, seed).start_pose(start_height, reach(morphology))


@lru_cache(maxsize=4)
def ground(spec: str, seed: int = 0) -> Ground:
    """The geometry of terrain ``spec`` with ``seed``, built once per process and reused."""
    terrain = parse_terrain(spec)
    if terrain.kind == "rough":
        dx, dy = ROUGH_SPACING, ROUGH_SPACING
        heights = rough_heights(terrain.height, seed)
    elif terrain.kind == "steps":
        return Ground(terrain, boxes=steps_boxes(terrain.height, terrain.tread), floor=0.0)
    else:
        return Ground(terrain)
    # float32, as both engines store heights: the array they are given is this one exactly
    heights = heights.astype(np.float32).astype(np.float64)
    heights.setflags(write=False)
    field = Heightfield(heights, -EXTENT_BACK, -EXTENT_SIDE, dx, dy)
    return Ground(terrain, field, floor=field.low - FLOOR_BELOW)
