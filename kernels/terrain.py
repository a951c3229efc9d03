"""Height lookups on the terrain heightfield (critic height map, foot clearance, spawn heights)."""

import warp as wp

__all__ = ["sample_height_scan", "sample_heights_at_points", "terrain_height"]


@wp.func
def terrain_height(heights: wp.array2d(dtype=wp.float32), origin: wp.vec2, cell_size: float, x: float, y: float):
    """Bilinear height [m] at world ``(x, y)``; ``heights[ix, iy]`` sits at ``origin + cell_size * (ix, iy)``.

    Points outside the grid take the height of the nearest border sample.
    """
    nx = heights.shape[0]
    ny = heights.shape[1]
    u = wp.clamp((x - origin[0]) / cell_size, 0.0, float(nx - 1))
    v = wp.clamp((y - origin[1]) / cell_size, 0.0, float(ny - 1))
    i0 = wp.min(int(u), nx - 2)
    j0 = wp.min(int(v), ny - 2)
    fu = u - float(i0)
    fv = v - float(j0)
    h00 = heights[i0, j0]
    h10 = heights[i0 + 1, j0]
    h01 = heights[i0, j0 + 1]
    h11 = heights[i0 + 1, j0 + 1]
    return (h00 * (1.0 - fu) + h10 * fu) * (1.0 - fv) + (h01 * (1.0 - fu) + h11 * fu) * fv


@wp.kernel
def sample_height_scan(
    body_q: wp.array(dtype=wp.transform),
    base_body: wp.array(dtype=wp.int32),
    scan_points: wp.array(dtype=wp.vec2),
    heights: wp.array2d(dtype=wp.float32),
    origin: wp.vec2,
    cell_size: float,
    scan: wp.array2d(dtype=wp.float32),
):
    """Terrain height [m] under a yaw-aligned grid of points around each base.

    Args:
        body_q: Body poses of all worlds.
        base_body: Base body index of each env.
        scan_points: Scan offsets in the base's yaw frame, shape (points,) [m].
        heights: Terrain heights, shape (nx, ny) [m].
        origin: World position of ``heights[0, 0]`` [m].
        cell_size: Grid spacing [m].
        scan: Output heights, shape (envs, points) [m].
    """
    env, k = wp.tid()
    pose = body_q[base_body[env]]
    p = wp.transform_get_translation(pose)
    heading = wp.quat_rotate(wp.transform_get_rotation(pose), wp.vec3(1.0, 0.0, 0.0))
    yaw = wp.atan2(heading[1], heading[0])
    c = wp.cos(yaw)
    s = wp.sin(yaw)
    o = scan_points[k]
    x = p[0] + c * o[0] - s * o[1]
    y = p[1] + s * o[0] + c * o[1]
    scan[env, k] = terrain_height(heights, origin, cell_size, x, y)


@wp.kernel
def sample_heights_at_points(
    points: wp.array2d(dtype=wp.vec3),
    heights: wp.array2d(dtype=wp.float32),
    origin: wp.vec2,
    cell_size: float,
    out: wp.array2d(dtype=wp.float32),
):
    """Terrain height [m] under each world point, shape (envs, points)."""
    env, k = wp.tid()
    p = points[env, k]
    out[env, k] = terrain_height(heights, origin, cell_size, p[0], p[1])
