"""The episode means: what rsl-rl's runner prints and logs of the episodes that ended in a step.

rsl-rl averages each ``extras["log"]`` entry over the rollout's steps; every entry here is a mean over the episodes
that ended in one step, so the terms' sums read per second of episode (legged_gym's convention).
"""

from __future__ import annotations

import torch

__all__ = ["episode_means"]


def episode_means(env, done: torch.Tensor, count: int | torch.Tensor) -> dict[str, torch.Tensor]:
    """Means over the ``count`` (> 0) episodes of ``env`` that ended this step (``done``, a boolean per env).

    Reward terms as ``Episode_Reward/<term>`` [reward/s], the mean tracking error over the episode
    ``Metrics/vel_tracking_error`` [m/s], the share of falls ``Metrics/fall_rate`` and of non-finite worlds, and the
    curricula's state (terrain level, command range, force scale, reward-ramp scales). Weighted sums, without
    boolean indexing: no host synchronization on the GPU.
    """
    log: dict[str, torch.Tensor] = {}
    w = done.float() / count
    duration = env.cfg.terminations.episode_length_s
    for name, sums in env.episode_sums.items():
        log[f"Episode_Reward/{name}"] = (sums * w).sum() / duration
    steps = env.episode_steps.clamp(min=1).float()
    log["Metrics/vel_tracking_error"] = (env.episode_vel_error / steps * w).sum()
    log["Metrics/fall_rate"] = ((env.terminated & ~env.time_out_buf).float() * w).sum()
    log["Episode_Termination/non_finite"] = (env.non_finite.float() * w).sum()
    if env.curriculum is not None:
        log["Curriculum/terrain_level"] = env.curriculum.mean_level()
    if env.cfg.commands.curriculum:
        log["Curriculum/max_command_x"] = env.commands_manager.lin_vel_x_bounds[1]
    if env.cfg.disturbance.curriculum_steps > 0:
        log["Curriculum/disturbance_scale"] = env.sim.disturbance.force_scale[0]
    for i, name in enumerate(env.reward_ramp.names):
        log[f"Curriculum/weight_scale_{name}"] = env.reward_ramp.scale[i]
    return log
