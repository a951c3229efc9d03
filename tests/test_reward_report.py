"""The reward report: per-term reward rates from the env's own sums, and the share of steps clipped at zero."""

import pytest
import torch

from hfplp_newton.evaluation.reward_report import reward_breakdown

from .conftest import make_env


def test_action_terms_match_a_hand_computed_constant_action():
    # a constant action a from the reset (actions zeroed): action_rate pays |a|^2 once (step 1),
    # smoothness |a|^2 twice (step 1: a - 0 + 0, step 2: a - 2a + 0), then nothing
    env = make_env(2, overrides=["env.disturbance.enabled=false", "env.rewards.weights.smoothness=-0.01"])
    a = torch.full((env.num_envs, env.num_actions), 0.1)
    steps = 10
    out = reward_breakdown(env, lambda obs: (a, None), steps)
    w = env.cfg.rewards.weights
    per_step_sq = float(a[0].square().sum())
    assert out["action_rate"] == pytest.approx(w["action_rate"] * per_step_sq / steps, rel=1e-4)
    assert out["smoothness"] == pytest.approx(w["smoothness"] * 2 * per_step_sq / steps, rel=1e-4, abs=1e-9)
    assert out["total"] == pytest.approx(sum(v for k, v in out.items() if k not in ("termination", "total", "clipped_steps")))
    assert 0.0 <= out["clipped_steps"] <= 1.0


def test_a_penalty_larger_than_any_gain_clips_every_step():
    env = make_env(2, overrides=["env.disturbance.enabled=false", "env.rewards.weights.joint_tracking=-1000.0"])
    out = reward_breakdown(env, lambda obs: (torch.full((env.num_envs, env.num_actions), 0.5), None), 6)
    assert out["joint_tracking"] < -1.0 and out["total"] < 0.0 and out["clipped_steps"] == 1.0
    with pytest.raises(ValueError, match="steps must be positive"):
        reward_breakdown(env, lambda obs: None, 0)
