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

    def state_dict(self) -> dict[str, torch.Tensor]:
        """The curriculum's progress, for a checkpoint: every env's level (row)."""
        return {"levels": self.levels.cpu().clone()}

    def load_state_dict(self, state: dict[str, torch.Tensor]) -> None:
        """Restore :meth:`state_dict` (in place, so a recorded env-step graph keeps reading it).

        Raises:
            ValueError: If the levels are for another number of envs or beyond the terrain's rows.
        """
        levels = torch.as_tensor(state["levels"]).to(self.levels.device, torch.long)
        if levels.shape != self.levels.shape:
            raise ValueError(f"terrain levels saved for {tuple(levels.shape)} envs, this env has {tuple(self.levels.shape)}")
        if levels.numel() and (int(levels.min()) < 0 or int(levels.max()) >= self.num_rows):
            raise ValueError(f"terrain levels {int(levels.min())}..{int(levels.max())} outside this terrain's 0..{self.num_rows - 1}")
        self.levels.copy_(levels)
