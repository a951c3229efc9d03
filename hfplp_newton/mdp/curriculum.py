"""Terrain-level curriculum (legged_gym): walk far enough to go up a row, too short to go down."""

from __future__ import annotations

import torch

from ..terrain import TerrainMap

__all__ = ["TerrainCurriculum"]


class TerrainCurriculum:
    """Each env's terrain row (difficulty) and column (type), and the centre it starts from."""

    def __init__(
        self, terrain: TerrainMap, size: float, num_envs: int, max_init_level: int, enabled: bool, device, generator
    ):
        self.centers = torch.as_tensor(terrain.centers, dtype=torch.float32, device=device)
        self.num_rows, self.num_cols = terrain.centers.shape[:2]
        self.enabled = enabled
        self.generator = generator
        top = min(max_init_level, self.num_rows - 1) if enabled else self.num_rows - 1
        self.levels = torch.randint(0, top + 1, (num_envs,), generator=generator, device=device)
        self.types = torch.arange(num_envs, device=device) % self.num_cols
        self.half_size = size / 2.0

    def origins(self) -> torch.Tensor:
        """Centre of every env's sub-terrain, (envs, 3) [m]."""
        return self.centers[self.levels, self.types]

    def update(self, env_mask: torch.Tensor, distance: torch.Tensor, commanded_distance: torch.Tensor) -> None:
        """Move masked envs up a level if they walked past half a sub-terrain, down if under half the command."""
        if not self.enabled:
            return
        mask = env_mask.to(torch.bool)
        up = distance > self.half_size
        down = (distance < 0.5 * commanded_distance) & ~up
        levels = self.levels + up.long() - down.long()
        # Envs that beat the hardest row are sent back to a random row, as in legged_gym.
        beyond = levels >= self.num_rows
        random_levels = torch.randint(0, self.num_rows, levels.shape, generator=self.generator, device=levels.device)
        levels = torch.where(beyond, random_levels, levels.clamp(min=0))
        self.levels = torch.where(mask, levels, self.levels)

    def mean_level(self) -> torch.Tensor:
        return self.levels.float().mean()
