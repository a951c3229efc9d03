"""Terrain generation, the height lookups, and that Newton's heightfield is the generated one."""

import math

import numpy as np
import pytest
import torch
import warp as wp

from hfplp_newton.config import ConfigError, TerrainCfg
from hfplp_newton.kernels import sample_height_scan, sample_heights_at_points
from hfplp_newton.terrain import generate_terrain

from .conftest import make_env


def _small_terrain(**kw) -> TerrainCfg:
    base = dict(num_rows=3, num_cols=7, size=4.0, border=1.0)
    base.update(kw)
    return TerrainCfg(kind="heightfield", **base)


def test_grid_layout_and_determinism():
    cfg = _small_terrain()
    a, b = generate_terrain(cfg), generate_terrain(cfg)
    np.testing.assert_array_equal(a.heights, b.heights)
    assert a.heights.shape == (3 * 40 + 2 * 10 + 1, 7 * 40 + 2 * 10 + 1)
    assert a.col_types == ["flat", "rough", "slope_up", "slope_down", "stairs_up", "stairs_down", "obstacles"]
    # harder rows are rougher: the height range of the stairs column grows with the row
    col = a.col_types.index("stairs_up")
    spans = [np.ptp(a.heights[10 + i * 40 : 10 + (i + 1) * 40, 10 + col * 40 : 10 + (col + 1) * 40]) for i in range(3)]
    assert spans[0] < spans[1] < spans[2]
    # the centres sit on the surface
    np.testing.assert_allclose(a.centers[..., 2], a.height_at(a.centers[..., 0], a.centers[..., 1]))


def test_bad_terrain_config_is_named():
    with pytest.raises(ConfigError, match="env.terrain.proportions"):
        generate_terrain(_small_terrain(proportions={"lava": 1.0}))
    with pytest.raises(ConfigError, match="env.terrain.cell_size"):
        generate_terrain(_small_terrain(cell_size=0.0))


def test_height_kernels_match_numpy_bilinear():
    terrain = generate_terrain(_small_terrain(proportions={"rough": 1.0}))
    rng = np.random.default_rng(0)
    nx, ny = terrain.heights.shape
    pts = np.stack([rng.uniform(-1, nx * 0.1 + 1, (2, 64)), rng.uniform(-1, ny * 0.1 + 1, (2, 64))], -1)
    pts3 = np.concatenate([pts, np.zeros((2, 64, 1))], -1).astype(np.float32)
    out = wp.zeros((2, 64), dtype=wp.float32)
    heights = wp.array(terrain.heights)
    wp.launch(sample_heights_at_points, dim=(2, 64), inputs=[wp.array(pts3, dtype=wp.vec3), heights, wp.vec2(0.0, 0.0), 0.1],
              outputs=[out], device="cpu")
    np.testing.assert_allclose(out.numpy(), terrain.height_at(pts[..., 0], pts[..., 1]), atol=1e-5)

    # the scan pattern turns with the base's yaw
    yaw = 0.7
    pose = np.array([[5.0, 6.0, 0.5, 0.0, 0.0, math.sin(yaw / 2), math.cos(yaw / 2)]], np.float32)
    offsets = np.array([[1.0, 0.0], [0.0, 1.0], [-0.5, 0.3]], np.float32)
    scan = wp.zeros((1, 3), dtype=wp.float32)
    wp.launch(sample_height_scan, dim=(1, 3),
              inputs=[wp.array(pose, dtype=wp.transform), wp.array([0], dtype=wp.int32), wp.array(offsets, dtype=wp.vec2),
                      heights, wp.vec2(0.0, 0.0), 0.1], outputs=[scan], device="cpu")
    c, s = math.cos(yaw), math.sin(yaw)
    x = 5.0 + c * offsets[:, 0] - s * offsets[:, 1]
    y = 6.0 + s * offsets[:, 0] + c * offsets[:, 1]
    np.testing.assert_allclose(scan.numpy()[0], terrain.height_at(x, y), atol=1e-5)


def test_robot_stands_on_the_generated_heightfield():
    """Feet in contact rest on the generated heights: Newton's heightfield is the terrain we generated."""
    env = make_env(
        2,
        overrides=[
            "env.terrain.kind=heightfield",
            "env.terrain.num_rows=2",
            "env.terrain.num_cols=2",
            "env.terrain.size=4.0",
            "env.terrain.border=1.0",
            'env.terrain.proportions={rough = 1.0}',
            "env.terrain.rough_amplitude=[0.06, 0.1]",
            "env.terminations.base_contact=false",
        ],
    )
    spawn_ground = env.sim.heights_at(env.base_pos.unsqueeze(1)).squeeze(1)
    torch.testing.assert_close(env.base_pos[:, 2] - spawn_ground, torch.full((2,), env.cfg.robot.init_height), atol=2e-3, rtol=0)
    for _ in range(50):
        env.step(torch.zeros(env.num_envs, env.num_actions))
    contact = env.foot_contact
    assert contact.sum() >= 4, "the robots should stand on some feet"
    assert env.foot_height[contact].abs().max() < 0.015
    assert env.height_scan_values.std() > 0.01  # the scan sees rough ground
