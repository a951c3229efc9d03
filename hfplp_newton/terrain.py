"""Curriculum terrain: a grid of heightfield sub-terrains, rows by difficulty, columns by type.

The grid follows legged_gym's layout. Heights are a numpy array ``heights[ix, iy]`` [m] sampled
at ``origin + cell_size * (ix, iy)``; :func:`add_terrain_shape` hands them to Newton as one
heightfield shape shared by all worlds, and the kernels in ``kernels/terrain.py`` look them up.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .config import ConfigError, TerrainCfg

__all__ = ["TERRAIN_TYPES", "TerrainMap", "add_terrain_shape", "generate_terrain"]

TERRAIN_TYPES = ("flat", "rough", "slope_up", "slope_down", "stairs_up", "stairs_down", "obstacles")
_PLATFORM = 2.0  # flat spawn platform at the centre of sloped, stepped and obstacle terrains [m]


@dataclass
class TerrainMap:
    """Generated terrain and where each sub-terrain's centre is."""

    heights: np.ndarray
    """Heights [m], shape (nx, ny)."""
    origin: tuple[float, float]
    """World position of ``heights[0, 0]`` [m]."""
    cell_size: float
    centers: np.ndarray
    """Centre of every sub-terrain at ground level, shape (rows, cols, 3) [m]."""
    col_types: list[str]
    """Terrain type of each column."""

    def height_at(self, x: np.ndarray, y: np.ndarray) -> np.ndarray:
        """Bilinear height [m] at world points (numpy twin of ``kernels.terrain.terrain_height``)."""
        nx, ny = self.heights.shape
        u = np.clip((np.asarray(x) - self.origin[0]) / self.cell_size, 0.0, nx - 1)
        v = np.clip((np.asarray(y) - self.origin[1]) / self.cell_size, 0.0, ny - 1)
        i0 = np.minimum(u.astype(int), nx - 2)
        j0 = np.minimum(v.astype(int), ny - 2)
        fu, fv = u - i0, v - j0
        h = self.heights
        return (h[i0, j0] * (1 - fu) + h[i0 + 1, j0] * fu) * (1 - fv) + (
            h[i0, j0 + 1] * (1 - fu) + h[i0 + 1, j0 + 1] * fu
        ) * fv


def _column_types(cfg: TerrainCfg) -> list[str]:
    unknown = sorted(set(cfg.proportions) - set(TERRAIN_TYPES))
    if unknown:
        raise ConfigError(f"unknown terrain type(s) {unknown} in env.terrain.proportions; valid: {list(TERRAIN_TYPES)}")
    weights = np.array([max(cfg.proportions.get(t, 0.0), 0.0) for t in TERRAIN_TYPES])
    if weights.sum() <= 0.0:
        raise ConfigError("env.terrain.proportions must give at least one terrain type a positive share")
    cumulative = np.cumsum(weights / weights.sum())
    return [TERRAIN_TYPES[int(np.searchsorted(cumulative, (j + 0.5) / cfg.num_cols))] for j in range(cfg.num_cols)]


def _lerp(bounds: list[float], d: float) -> float:
    return bounds[0] + (bounds[1] - bounds[0]) * d


def _centre_distance(n: int, cell: float) -> np.ndarray:
    """Chebyshev distance [m] of every cell from the sub-terrain centre."""
    c = (np.arange(n) - (n - 1) / 2.0) * cell
    return np.maximum(np.abs(c)[:, None], np.abs(c)[None, :])


def _sub_terrain(kind: str, d: float, n: int, cfg: TerrainCfg, rng: np.random.Generator) -> np.ndarray:
    cell = cfg.cell_size
    r = _centre_distance(n, cell)
    outside = np.clip(r - _PLATFORM / 2.0, 0.0, None)
    if kind == "flat":
        return np.zeros((n, n))
    if kind == "rough":
        amp = _lerp(cfg.rough_amplitude, d)
        coarse = rng.uniform(-amp, amp, size=(n // 2 + 2, n // 2 + 2))
        idx = np.arange(n) / 2.0
        i0 = idx.astype(int)
        f = idx - i0
        rows = coarse[i0] * (1 - f)[:, None] + coarse[i0 + 1] * f[:, None]
        return rows[:, i0] * (1 - f)[None, :] + rows[:, i0 + 1] * f[None, :]
    if kind in ("slope_up", "slope_down"):
        sign = 1.0 if kind == "slope_up" else -1.0
        return sign * cfg.max_slope * d * outside
    if kind in ("stairs_up", "stairs_down"):
        sign = 1.0 if kind == "stairs_up" else -1.0
        step = _lerp(cfg.step_height, d)
        return sign * step * np.ceil(outside / cfg.step_width)
    if kind == "obstacles":
        h = np.zeros((n, n))
        height = _lerp(cfg.obstacle_height, d)
        for _ in range(20):
            w, length = rng.integers(int(0.5 / cell), int(2.0 / cell) + 1, size=2)
            x, y = rng.integers(0, n - 1, size=2)
            h[x : x + w, y : y + length] = rng.choice([-1.0, 1.0]) * rng.uniform(0.5, 1.0) * height
        h[r < _PLATFORM / 2.0] = 0.0
        return h
    raise ConfigError(f"unknown terrain type {kind!r}; valid: {list(TERRAIN_TYPES)}")


def generate_terrain(cfg: TerrainCfg) -> TerrainMap:
    """Build the curriculum grid described by ``cfg`` (deterministic for a given ``cfg.seed``).

    Raises:
        ConfigError: On a non-positive size, cell size or grid dimension, or unknown terrain types.
    """
    for name in ("size", "cell_size"):
        if getattr(cfg, name) <= 0.0:
            raise ConfigError(f"env.terrain.{name} must be positive, got {getattr(cfg, name)}")
    for name in ("num_rows", "num_cols"):
        if getattr(cfg, name) < 1:
            raise ConfigError(f"env.terrain.{name} must be at least 1, got {getattr(cfg, name)}")
    if cfg.border < 0.0:
        raise ConfigError(f"env.terrain.border must be non-negative, got {cfg.border}")
    rng = np.random.default_rng(cfg.seed)
    col_types = _column_types(cfg)
    n = int(round(cfg.size / cfg.cell_size))
    b = int(round(cfg.border / cfg.cell_size))
    heights = np.zeros((cfg.num_rows * n + 2 * b + 1, cfg.num_cols * n + 2 * b + 1))
    centers = np.zeros((cfg.num_rows, cfg.num_cols, 3))
    for i in range(cfg.num_rows):
        difficulty = i / max(cfg.num_rows - 1, 1)
        for j, kind in enumerate(col_types):
            x0, y0 = b + i * n, b + j * n
            heights[x0 : x0 + n, y0 : y0 + n] = _sub_terrain(kind, difficulty, n, cfg, rng)
            centers[i, j, :2] = ((x0 + n / 2.0) * cfg.cell_size, (y0 + n / 2.0) * cfg.cell_size)
    terrain = TerrainMap(heights.astype(np.float32), (0.0, 0.0), cfg.cell_size, centers, col_types)
    centers[..., 2] = terrain.height_at(centers[..., 0], centers[..., 1])
    return terrain


def add_terrain_shape(builder, terrain: TerrainMap, cfg) -> int:
    """Add ``terrain`` to a Newton ``ModelBuilder`` as one static heightfield shape; returns its index."""
    import newton
    import warp as wp

    nx, ny = terrain.heights.shape
    hx, hy = (nx - 1) * terrain.cell_size / 2.0, (ny - 1) * terrain.cell_size / 2.0
    lo, hi = float(terrain.heights.min()), float(terrain.heights.max())
    if hi - lo < 1e-6:
        hi = lo + 1e-3  # a flat field still needs a height range
    # Newton's heightfield rows run along y and columns along x.
    field = newton.Heightfield(data=terrain.heights.T.copy(), nrow=ny, ncol=nx, hx=hx, hy=hy, min_z=lo, max_z=hi)
    shape_cfg = builder.default_shape_cfg.copy()
    shape_cfg.mu = cfg.friction
    center = wp.vec3(terrain.origin[0] + hx, terrain.origin[1] + hy, 0.0)
    return builder.add_shape_heightfield(
        xform=wp.transform(center, wp.quat_identity()), heightfield=field, cfg=shape_cfg, label="terrain"
    )
