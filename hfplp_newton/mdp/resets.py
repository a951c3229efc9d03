"""Resets: where and how a robot starts an episode, and the checks of the settings that shape it."""

from __future__ import annotations

import torch

from ..config import ConfigError, EnvCfg
from ..math import quat_from_yaw

__all__ = ["check_episode_config", "reset_robot_state"]


def check_episode_config(cfg: EnvCfg) -> None:
    """Validate the reset ranges and the episode and termination settings (before the env is built)."""
    r = cfg.robot
    for key in ("init_yaw", "init_joint_pos_scale"):
        bounds = getattr(r, key)
        if len(bounds) != 2 or bounds[0] > bounds[1]:
            raise ConfigError(f"env.robot.{key} must be a [min, max] range, got {bounds}")
    for key in ("init_base_vel", "init_xy_offset"):
        if getattr(r, key) < 0.0:
            raise ConfigError(f"env.robot.{key} must be non-negative, got {getattr(r, key)}")
    t = cfg.terminations
    if t.episode_length_s <= 0.0:
        raise ConfigError(f"env.terminations.episode_length_s must be positive, got {t.episode_length_s}")
    if t.min_base_height < 0.0 or t.min_base_height_s < 0.0:
        raise ConfigError(
            f"env.terminations.min_base_height and min_base_height_s must be non-negative, got {t.min_base_height}, {t.min_base_height_s}"
        )


def reset_robot_state(env, mask: torch.Tensor) -> None:
    """Spawn at the env origin with a random xy offset and heading, a scaled default pose, a small twist."""
    n, dev, g = env.num_envs, env.device, env.generator
    lay, j, rcfg = env.sim.layout, env.sim.num_joints, env.cfg.robot

    def uniform(lo: float, hi: float, *shape) -> torch.Tensor:
        return lo + (hi - lo) * torch.rand(*shape, generator=g, device=dev)

    q = env.initial_joint_q.clone()
    qd = torch.zeros_like(env.sim.joint_qd)
    pos = env.env_origins.clone()
    if env.curriculum is not None:
        pos[:, :2] += uniform(-rcfg.init_xy_offset, rcfg.init_xy_offset, n, 2)
        pos[:, 2] = env.sim.heights_at(pos.unsqueeze(1)).squeeze(1)
    pos[:, 2] += rcfg.init_height
    q[:, 0:3] = pos
    q[:, 3:7] = quat_from_yaw(uniform(*rcfg.init_yaw, n))
    joints = env.default_joint_pos * uniform(*rcfg.init_joint_pos_scale, n, j)
    q[:, lay.joint_coords] = joints.clamp(env.joint_limits[:, 0], env.joint_limits[:, 1])
    qd[:, 0:6] = uniform(-rcfg.init_base_vel, rcfg.init_base_vel, n, 6)
    env.sim.write_state(mask, q, qd)
    env.sim.contact_force.masked_fill_(mask.view(-1, 1, 1), 0.0)  # the last episode's contacts are gone
    env.sim.actuator.tau_applied.masked_fill_(mask.view(-1, 1), 0.0)  # and so is its torque (observed as joint_torque)
