"""Curricula: terrain levels (legged_gym: walk far enough to go up a row, too short to go down) and
reward weights that grow from zero (``env.rewards.ramp_steps``)."""

from __future__ import annotations

import torch

from ..config import ConfigError
from ..terrain import TerrainMap

__all__ = ["RewardWeightRamp", "TerrainCurriculum"]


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


class RewardWeightRamp:
    """A weight curriculum: in a fresh training run each named reward term's weight grows linearly
    from 0 to its configured value over its number of policy steps (``env.rewards.ramp_steps``).

    The env multiplies the term by :meth:`scale_of` and calls :meth:`advance` once per step, inside
    the recorded env step; a checkpoint keeps the progress. Outside training (play, evaluation) the
    weights stay at their full value.
    """

    def __init__(self, ramp_steps: dict[str, int], weights: dict[str, float], device: torch.device | str):
        for name, steps in ramp_steps.items():
            if not weights.get(name):
                raise ConfigError(f"env.rewards.ramp_steps: {name!r} has no non-zero weight in env.rewards.weights")
            if isinstance(steps, bool) or not isinstance(steps, int) or steps <= 0:
                raise ConfigError(f"env.rewards.ramp_steps[{name!r}] must be a positive integer of policy steps, got {steps!r}")
        self.names = list(ramp_steps)
        self.increment = torch.tensor([1.0 / ramp_steps[n] for n in self.names], device=device)
        self.scale = torch.ones(len(self.names), device=device)
        """Fraction of each term's weight in force, in [0, 1]; full unless :meth:`start` was called."""

    def scale_of(self, name: str) -> torch.Tensor | None:
        """The 0-d view of ``name``'s current fraction (read at every step), or None if it is not ramped."""
        return self.scale[self.names.index(name)] if name in self.names else None

    def start(self) -> None:
        """Begin every ramp at zero weight: a fresh training run."""
        self.scale.zero_()

    def advance(self) -> None:
        """One policy step along every ramp."""
        if self.names:
            self.scale.add_(self.increment).clamp_(max=1.0)

    def state_dict(self) -> dict[str, object]:
        return {"names": list(self.names), "scale": self.scale.cpu().clone()}

    def load_state_dict(self, state: dict[str, object]) -> None:
        """Restore :meth:`state_dict` in place; terms not ramped in the checkpoint start at full weight.

        Raises:
            ValueError: If a saved fraction is outside [0, 1].
        """
        saved = dict(zip(state["names"], torch.as_tensor(state["scale"]).tolist()))
        for i, name in enumerate(self.names):
            value = float(saved.get(name, 1.0))
            if not 0.0 <= value <= 1.0:
                raise ValueError(f"reward ramp of {name!r} saved at {value}, outside [0, 1]")
            self.scale[i] = value
