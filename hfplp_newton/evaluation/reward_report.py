"""Where the training reward goes: each reward term per second, and how often the clip at zero binds.

legged_gym's reward (``env.rewards.only_positive``) clips the sum of the terms at zero before the
termination penalty. When the penalties of a reward set outweigh what a policy earns, most steps are
clipped: the policy then sees a reward of zero whatever it does, and the penalties' gradient is gone
too. This report measures a checkpoint under its own training conditions, with the policy's mean
action and with actions sampled from its Gaussian (what PPO sees, exploration noise included: terms
on action differences, e.g. ``smoothness`` and ``action_rate``, charge the noise):

- ``<mode>_per_s``: the term's weighted value per second of episode (the env's ``Episode_Reward/<term>``);
- the summary rows ``total`` (every term but termination, before the clip) and ``clipped_steps``
  (the share of env-steps whose ``total`` is below zero, i.e. clipped to zero).
"""

from __future__ import annotations

from collections.abc import Callable

import torch

__all__ = ["REWARD_REPORT_COLUMNS", "reward_breakdown"]

REWARD_REPORT_COLUMNS = ("term", "weight", "mean_action_per_s", "sampled_per_s")


def reward_breakdown(env, act: Callable, steps: int) -> dict[str, float]:
    """Mean per-second value of every reward term of ``env`` over ``steps`` policy steps of ``act``.

    Args:
        env: A :class:`~hfplp_newton.env.LocomotionEnv` (or a wrapper whose ``env`` is one); it is reset first.
        act: obs -> (actions, the policy's mean action or None), called once per step; the mean goes to
            the terms that charge it (``env.rewards.joint_tracking_target``, ``action_terms_target``).
        steps: Policy steps to average over.

    Returns:
        term -> weighted value per second, plus ``total`` (the sum of every term but termination, before
        the clip at zero) and ``clipped_steps`` (the share of env-steps with ``total`` < 0). The step on
        which an env's episode ends is left out (the env zeroes its sums in the reset).
    """
    base = getattr(env, "env", env)
    if steps < 1:
        raise ValueError(f"steps must be positive, got {steps}")
    names = list(base.episode_sums)
    sums = {name: torch.zeros((), device=base.device) for name in names}
    clipped = torch.zeros((), device=base.device)
    counted = torch.zeros((), device=base.device)
    obs = env.reset()
    with torch.inference_mode():
        for _ in range(steps):
            before = {name: base.episode_sums[name].clone() for name in names}
            actions, mean = act(obs)
            obs, _, done, _ = env.step(actions) if mean is None else env.step(actions, action_mean=mean)
            kept = ~done
            total = torch.zeros(base.num_envs, device=base.device)
            for name in names:
                delta = base.episode_sums[name] - before[name]
                sums[name] += delta[kept].sum()
                if name != "termination":
                    total += delta
            clipped += (total[kept] < 0).sum()
            counted += kept.sum()
    seconds = counted.clamp(min=1) * base.dt
    out = {name: float(sums[name] / seconds) for name in names}
    out["total"] = sum(v for name, v in out.items() if name != "termination")
    out["clipped_steps"] = float(clipped / counted.clamp(min=1))
    return out
