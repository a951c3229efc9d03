"""Disturbance schedule state (Warp arrays, torch views) and the launches of its kernels."""

from __future__ import annotations

import numpy as np
import torch
import warp as wp

from .config import ConfigError, DisturbanceCfg
from .kernels import advance_disturbance_schedule, advance_force_curriculum, apply_base_force, reset_disturbance_schedule

__all__ = ["DisturbanceGenerator"]


def _check_range(lo: list[float], hi: list[float], key_lo: str, key_hi: str, size: int) -> None:
    if len(lo) != size or len(hi) != size:
        raise ConfigError(f"{key_lo} and {key_hi} must have {size} entries, got {lo} and {hi}")
    for a, b in zip(lo, hi, strict=True):
        if a > b:
            raise ConfigError(f"{key_lo} must not exceed {key_hi}, got {lo} and {hi}")


class DisturbanceGenerator:
    """Random base forces, impulses and a constant pull, per env.

    ``force_ext`` (envs, 3) [N] is the world-frame force in effect, excluding one-substep impulses:
    what the critic sees and the disturbance observer learns (with the payload's weight added by
    the env).
    """

    def __init__(self, cfg: DisturbanceCfg, num_envs: int, base_body: wp.array, seed: int, device: str):
        key = "env.disturbance."
        _check_range(cfg.force_min, cfg.force_max, key + "force_min", key + "force_max", 3)
        if len(cfg.duration_s) != 2 or not 0.0 < cfg.duration_s[0] <= cfg.duration_s[1]:
            raise ConfigError(f"{key}duration_s must be [min, max] with 0 < min <= max, got {cfg.duration_s}")
        if not 0.0 <= cfg.disturbed_fraction <= 1.0:
            raise ConfigError(f"{key}disturbed_fraction must lie in [0, 1], got {cfg.disturbed_fraction}")
        if cfg.impulse_interval_s < 0.0:
            raise ConfigError(f"{key}impulse_interval_s must be non-negative, got {cfg.impulse_interval_s}")
        if len(cfg.pull) != 3 or len(cfg.impulse_max) != 3:
            raise ConfigError(f"{key}pull and {key}impulse_max must have 3 entries")
        if not isinstance(cfg.curriculum_steps, int) or cfg.curriculum_steps < 0:
            raise ConfigError(f"{key}curriculum_steps must be a non-negative integer, got {cfg.curriculum_steps!r}")
        self.cfg = cfg
        self.num_envs = num_envs
        self.device = device
        n = num_envs
        self.wp_rng_state = wp.array(
            np.array([wp.rand_init(seed, i) for i in range(n)], dtype=np.uint32), dtype=wp.uint32, device=device
        )
        self.wp_disturbed = wp.zeros(n, dtype=wp.int32, device=device)
        self.wp_force = wp.zeros(n, dtype=wp.vec3, device=device)
        self.wp_time_left = wp.zeros(n, dtype=wp.float32, device=device)
        self.wp_impulse_timer = wp.zeros(n, dtype=wp.float32, device=device)
        self.wp_impulse = wp.zeros(n, dtype=wp.vec3, device=device)
        self.wp_pull = wp.array(np.tile(np.asarray(cfg.pull, np.float32), (n, 1)), dtype=wp.vec3, device=device)
        self.wp_force_ext = wp.zeros(n, dtype=wp.vec3, device=device)
        self.wp_reset_mask = wp.zeros(n, dtype=wp.bool, device=device)
        self.wp_base_body = base_body
        """Base body index of each env in the model."""
        self.wp_force_scale = wp.ones(1, dtype=wp.float32, device=device)
        """Multiplier of the random force range (the curriculum's progress, 1 = full; an evaluation may go above)."""

        self.disturbed = wp.to_torch(self.wp_disturbed)
        self.pull = wp.to_torch(self.wp_pull)
        self.force_ext = wp.to_torch(self.wp_force_ext)
        self.impulse = wp.to_torch(self.wp_impulse)
        self._reset_mask = wp.to_torch(self.wp_reset_mask)
        self.force_scale = wp.to_torch(self.wp_force_scale)
        self._active = cfg.enabled

    @property
    def active(self) -> bool:
        """Whether the random schedule runs (the pull applies either way)."""
        return self._active

    def set_active(self, active: bool) -> None:
        """Switch the random schedule on or off; takes effect at each env's next reset."""
        self._active = bool(active)

    def start_curriculum(self) -> None:
        """Start the force curriculum (``curriculum_steps``) from zero force: a fresh training run."""
        if self.cfg.curriculum_steps > 0:
            self.force_scale.fill_(0.0)

    def state_dict(self) -> dict[str, torch.Tensor]:
        """The force curriculum's progress, for a checkpoint."""
        return {"force_scale": self.force_scale.cpu().clone()}

    def load_state_dict(self, state: dict[str, torch.Tensor]) -> None:
        """Restore :meth:`state_dict` in place.

        Raises:
            ValueError: If the saved share is not a single value in [0, 1].
        """
        scale = torch.as_tensor(state["force_scale"], dtype=torch.float32).flatten()
        if scale.numel() != 1 or not 0.0 <= float(scale[0]) <= 1.0:
            raise ValueError(f"disturbance force_scale must be one value in [0, 1], got {scale.tolist()}")
        self.force_scale.copy_(scale.to(self.force_scale.device))

    def reset(self, env_mask: torch.Tensor) -> None:
        """Start a new episode's schedule for the envs in the boolean ``env_mask``."""
        self._reset_mask.copy_(env_mask)
        cfg = self.cfg
        wp.launch(
            reset_disturbance_schedule,
            dim=self.num_envs,
            inputs=[
                self.wp_reset_mask,
                cfg.disturbed_fraction if self._active else 0.0,
                wp.vec2(*cfg.duration_s),
                cfg.impulse_interval_s,
            ],
            outputs=[self.wp_rng_state, self.wp_disturbed, self.wp_force, self.wp_time_left, self.wp_impulse_timer],
            device=self.device,
        )

    def advance(self, dt: float) -> None:
        """Advance the schedules (and the force curriculum) by one policy step of ``dt`` [s]."""
        cfg = self.cfg
        if cfg.curriculum_steps > 0:
            wp.launch(advance_force_curriculum, dim=1, inputs=[1.0 / cfg.curriculum_steps],
                      outputs=[self.wp_force_scale], device=self.device)
        wp.launch(
            advance_disturbance_schedule,
            dim=self.num_envs,
            inputs=[
                dt,
                wp.vec3(*cfg.force_min),
                wp.vec3(*cfg.force_max),
                self.wp_force_scale,
                wp.vec2(*cfg.duration_s),
                cfg.impulse_interval_s,
                wp.vec3(*cfg.impulse_max),
                self.wp_pull,
            ],
            outputs=[
                self.wp_rng_state,
                self.wp_disturbed,
                self.wp_force,
                self.wp_time_left,
                self.wp_impulse_timer,
                self.wp_impulse,
                self.wp_force_ext,
            ],
            device=self.device,
        )

    def apply(self, body_f: wp.array, substep: int, substep_dt: float) -> None:
        """Write the forces into ``body_f`` of each base for one substep."""
        wp.launch(
            apply_base_force,
            dim=self.num_envs,
            inputs=[self.wp_force_ext, self.wp_impulse, int(substep == 0), substep_dt, self.wp_base_body],
            outputs=[body_f],
            device=self.device,
        )
