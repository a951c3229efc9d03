"""Termination terms, one function each: ``(env) -> bool Tensor (envs,)``, True where the episode ends.

A fall is the robot falling (``env.terminations``): a termination shape touching the terrain, the base
tilted too far, the base low for a stated time, or a non-finite state. Contact with a prop, a payload
or the pendulum is not a fall: the contact sensor counts the terrain alone.
"""

from __future__ import annotations

import math

import torch

__all__ = ["base_low", "base_on_terrain", "base_tilted", "state_non_finite"]


def base_tilted(env, max_tilt: float) -> torch.Tensor:
    """The base's up axis more than ``max_tilt`` [rad] from vertical (upside down included)."""
    return env.projected_gravity[:, 2] > -math.cos(max_tilt)


def base_on_terrain(env) -> torch.Tensor:
    """A termination shape pressed on the terrain with more than 1 N."""
    return (env.sim.termination_terrain_force.norm(dim=-1) > 1.0).any(dim=1)


def base_low(env, min_height: float, limit_steps: int) -> torch.Tensor:
    """The base below ``min_height`` [m] above the terrain for ``limit_steps`` policy steps in a row.

    Advances ``env.low_base_steps`` (the consecutive steps so far), so call it once per step.
    """
    low = env.base_height < min_height
    env.low_base_steps.copy_(torch.where(low, env.low_base_steps + 1, 0))
    return env.low_base_steps >= limit_steps


def state_non_finite(env) -> torch.Tensor:
    """NaN or inf in the base or joint state: the world is reset alone (MuJoCo-Warp keeps worlds apart)."""
    finite = torch.isfinite(env.base_pos).all(dim=1) & torch.isfinite(env.joint_pos).all(dim=1)
    return ~(finite & torch.isfinite(env.joint_vel).all(dim=1))
