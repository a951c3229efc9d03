"""Velocity commands: uniform (v_x, v_y, yaw rate), re-sampled on a timer, with legged_gym's curriculum."""

from __future__ import annotations

import torch

from ..config import CommandCfg, ConfigError

__all__ = ["VelocityCommand"]


class VelocityCommand:
    """Per-env velocity command with its re-sampling timer."""

    def __init__(self, cfg: CommandCfg, num_envs: int, device, generator: torch.Generator):
        for key in ("lin_vel_x", "lin_vel_y", "ang_vel_yaw"):
            bounds = getattr(cfg, key)
            if len(bounds) != 2 or bounds[0] > bounds[1]:
                raise ConfigError(f"env.commands.{key} must be a [min, max] range, got {bounds}")
        if cfg.resampling_time_s <= 0.0:
            raise ConfigError(f"env.commands.resampling_time_s must be positive, got {cfg.resampling_time_s}")
        if cfg.curriculum and cfg.max_curriculum < max(abs(b) for b in cfg.lin_vel_x):
            raise ConfigError(
                f"env.commands.max_curriculum ({cfg.max_curriculum}) must cover env.commands.lin_vel_x {cfg.lin_vel_x}"
            )
        self.cfg = cfg
        self.generator = generator
        self.command = torch.zeros(num_envs, 3, device=device)
        self._ranges = torch.tensor([cfg.lin_vel_x, cfg.lin_vel_y, cfg.ang_vel_yaw], device=device)
        self.time_left = torch.zeros(num_envs, device=device)
        self.fixed: torch.Tensor | None = None

    def set_fixed(self, command: torch.Tensor | None) -> None:
        """Hold every env at ``command`` (3,) or (envs, 3) until cleared with None (evaluation)."""
        self.fixed = None if command is None else torch.as_tensor(command, dtype=torch.float32).to(self.command.device)
        if self.fixed is not None:
            self.command[:] = self.fixed

    def resample(self, env_mask: torch.Tensor) -> None:
        if self.fixed is not None:
            self.command[:] = self.fixed
            return
        mask = env_mask.to(torch.bool)
        # drawn for every env and kept where masked: no host synchronization
        u = torch.rand(self.command.shape[0], 4, generator=self.generator, device=self.command.device)
        lo, hi = self._ranges[:, 0], self._ranges[:, 1]
        cmd = lo + (hi - lo) * u[:, :3]
        cmd[:, :2] *= (cmd[:, :2].norm(dim=1, keepdim=True) > 0.2).float()  # tiny commands mean stand
        cmd *= (u[:, 3:] >= self.cfg.standing_fraction).float()
        self.command.copy_(torch.where(mask[:, None], cmd, self.command))
        self.time_left.masked_fill_(mask, self.cfg.resampling_time_s)

    def update_curriculum(self, mask: torch.Tensor, tracking_per_step: torch.Tensor, best_per_step: float) -> None:
        """Widen the v_x range by 0.5 m/s at each end (up to ``max_curriculum``) when the ``mask`` envs,
        whose episodes just ended, earned more than ``curriculum_threshold`` of ``best_per_step`` on average.

        Args:
            mask: (envs,) envs that reset now.
            tracking_per_step: (envs,) their tracking_lin_vel reward sum divided by the episode length in steps.
            best_per_step: The term's largest reward per step (its weight times the policy dt).
        """
        if not self.cfg.curriculum:
            return
        weight = mask.float()
        mean = (tracking_per_step * weight).sum() / weight.sum().clamp(min=1.0)
        good = (weight.sum() > 0) & (mean > self.cfg.curriculum_threshold * best_per_step)
        cap = self.cfg.max_curriculum
        wider = torch.stack([(self._ranges[0, 0] - 0.5).clamp(-cap, 0.0), (self._ranges[0, 1] + 0.5).clamp(0.0, cap)])
        self._ranges[0] = torch.where(good, wider, self._ranges[0])  # tensor ops: no host synchronization

    def state_dict(self) -> dict[str, torch.Tensor]:
        """The command curriculum's progress, for a checkpoint: the (v_x, v_y, yaw) ranges drawn from now."""
        return {"ranges": self._ranges.cpu().clone()}

    def load_state_dict(self, state: dict[str, torch.Tensor]) -> None:
        """Restore :meth:`state_dict` in place.

        Raises:
            ValueError: If the ranges are not three [min, max] pairs.
        """
        ranges = torch.as_tensor(state["ranges"], dtype=self._ranges.dtype)
        if ranges.shape != self._ranges.shape or bool((ranges[:, 0] > ranges[:, 1]).any()):
            raise ValueError(f"command ranges must be three [min, max] pairs, got {ranges.tolist()}")
        self._ranges.copy_(ranges.to(self._ranges.device))

    @property
    def lin_vel_x_bounds(self) -> torch.Tensor:
        """(2,) the v_x range commands are drawn from now [m/s] (widened by the curriculum), on the device."""
        return self._ranges[0]

    @property
    def lin_vel_x_range(self) -> tuple[float, float]:
        """:attr:`lin_vel_x_bounds` as floats (a host synchronization)."""
        lo, hi = self.lin_vel_x_bounds.tolist()
        return lo, hi

    def advance(self, dt: float) -> None:
        """Count down the timers and re-sample the commands that ran out."""
        self.time_left -= dt
        self.resample(self.time_left <= 0.0)
