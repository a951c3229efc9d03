"""A policy rescaled to another tau_ff scale acts the same: same torques, same trajectory, same noise in N·m."""

import os

import pytest
import torch

from hfplp_newton.config import ConfigError, config_to_dict
from hfplp_newton.evaluation.rollout import nominal_overrides
from hfplp_newton.io import atomic_torch_save, atomic_write_json
from hfplp_newton.rl.policy import load_policy, load_run_config
from hfplp_newton.rl.reparam import last_action_columns, rescale_feedforward
from hfplp_newton.rl.runner import load_checkpoint
from hfplp_newton.tasks import make_env
from hfplp_newton.tools.train import parse_args, train

from .conftest import TINY_TRAIN as TINY


def _rollout(run: str, steps: int = 25) -> tuple[torch.Tensor, torch.Tensor]:
    """Deterministic rollout: per step the feed-forward torques [N·m] and the joint positions [rad]."""
    cfg, ckpt = load_run_config(run, nominal_overrides(4, 0))
    env = make_env(cfg, "cpu")
    policy, _ = load_policy(cfg, ckpt, env, "cpu")
    obs, tau_ff, q = env.get_observations(), [], []
    for _ in range(steps):
        with torch.no_grad():
            obs = env.step(policy(obs))[0]
        tau_ff.append(env.sim.actuator.tau_ff.clone())
        q.append(env.joint_pos.clone())
    return torch.stack(tau_ff), torch.stack(q)


def _rescaled_run(run: str, out: str, torque_scale: float) -> str:
    """A run folder holding ``run``'s newest checkpoint rescaled to ``torque_scale``; returns the checkpoint."""
    cfg, ckpt = load_run_config(run)
    data = rescale_feedforward(cfg, load_checkpoint(ckpt, "cpu"), torque_scale)
    cfg.env.actuator.torque_scale = torque_scale
    os.makedirs(out)
    atomic_write_json(os.path.join(out, "config.json"), config_to_dict(cfg))
    path = os.path.join(out, os.path.basename(ckpt))
    atomic_torch_save(data, path)
    return path


def test_rescaled_policy_acts_the_same(tiny_hfplp_run, tmp_path):
    new = _rescaled_run(tiny_hfplp_run, str(tmp_path / "x5"), torque_scale=5.0)
    cfg_old, ckpt_old = load_run_config(tiny_hfplp_run)
    cfg_new, _ = load_run_config(new)
    assert cfg_old.env.actuator.torque_scale == 1.0 and cfg_new.env.actuator.torque_scale == 5.0
    tau_old, q_old = _rollout(tiny_hfplp_run)
    tau_new, q_new = _rollout(str(tmp_path / "x5"))
    assert tau_old.abs().max() > 0.05  # the policy's tau_ff is not zero, so the check has teeth
    torch.testing.assert_close(tau_new, tau_old, rtol=1e-4, atol=1e-5)
    torch.testing.assert_close(q_new, q_old, rtol=1e-4, atol=1e-5)
    # the exploration noise is the same in N·m: std x scale
    std_old = load_checkpoint(ckpt_old, "cpu")["actor_state_dict"]["distribution.std_param"]
    std_new = load_checkpoint(new, "cpu")["actor_state_dict"]["distribution.std_param"]
    torch.testing.assert_close(std_new[12:] * 5.0, std_old[12:] * 1.0)
    torch.testing.assert_close(std_new[:12], std_old[:12], rtol=0, atol=0)


def test_last_action_columns_are_the_tau_ff_half_of_each_history_slot(tiny_hfplp_run):
    cfg, _ = load_run_config(tiny_hfplp_run)
    cols = last_action_columns(cfg, 12)
    # HFPLP's o_t: ang vel 3, gravity 3, command 3, q 12, qd 12, tau 12, last action 24 = 69 per slot
    assert cols["critic"] == list(range(57, 69))
    assert cols["policy"] == [h * 69 + c for h in range(5) for c in range(57, 69)]


def test_rescale_refuses_position_policies_and_bad_scales(tiny_variants, tiny_hfplp_run):
    def rescale(run, scale):
        cfg, ckpt = load_run_config(run)
        return rescale_feedforward(cfg, load_checkpoint(ckpt, "cpu"), scale, source=run)

    with pytest.raises(ConfigError, match="torque_scale must be positive to rescale .*, got 0.0"):
        rescale(tiny_hfplp_run, 0.0)
    with pytest.raises(ConfigError, match="mode 'position'"):
        rescale(tiny_variants["DreamWaQ-FT"], 5.0)
    with pytest.raises(ConfigError, match="DAAC policy"):
        rescale(tiny_variants["HFPLP-DAAC"], 5.0)


def test_fine_tune_at_another_torque_scale_starts_from_the_same_policy(tiny_hfplp_run, tmp_path, capsys):
    args = parse_args(["--task", "hfplp", "--logdir", str(tmp_path), "--fine-tune", tiny_hfplp_run, *TINY,
                       "--max-iterations", "1", "--set", "env.actuator.torque_scale=4.0"])
    summary, _ = train(args)
    assert "rescaled" in capsys.readouterr().out
    trained = load_run_config(summary["run_dir"])[0]
    assert trained.env.actuator.torque_scale == 4.0
    assert trained.train.fine_tuned_from == os.path.abspath(load_run_config(tiny_hfplp_run)[1])  # its provenance
    # one small PPO update later, the tau_ff noise is still the trained one in N·m: std / 4 per action unit
    old = load_checkpoint(load_run_config(tiny_hfplp_run)[1], "cpu")["actor_state_dict"]["distribution.std_param"]
    new = load_checkpoint(summary["checkpoint"], "cpu")["actor_state_dict"]["distribution.std_param"]
    torch.testing.assert_close(new[12:], old[12:] / 4.0, rtol=0, atol=0.02)
    torch.testing.assert_close(new[:12], old[:12], rtol=0, atol=0.02)
