"""A policy rescaled to another tau_ff scale acts the same: same torques, same trajectory, same noise in N·m.
An actor given a longer history, or the stance odometry after it, acts the same; a critic re-wired to another critic
observation gives the same values."""

import os

import pytest
import torch

from hfplp_newton.config import ConfigError, config_to_dict
from hfplp_newton.evaluation.rollout import nominal_overrides
from hfplp_newton.io import atomic_torch_save, atomic_write_json
from hfplp_newton.rl.policy import load_policy, load_run_config
from hfplp_newton.rl.reparam import (
    PD_FRACTION_MODEL,
    critic_input_layout,
    extend_history,
    last_action_columns,
    reexpress_pd_fraction,
    remap_critic_inputs,
    rescale_feedforward,
)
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


def _save_run(cfg, data: dict, out: str, ckpt: str) -> str:
    """A run folder at ``out`` holding ``data`` as ``ckpt``'s file name beside ``cfg``; returns the checkpoint."""
    os.makedirs(out)
    atomic_write_json(os.path.join(out, "config.json"), config_to_dict(cfg))
    path = os.path.join(out, os.path.basename(ckpt))
    atomic_torch_save(data, path)
    return path


def _rescaled_run(run: str, out: str, torque_scale: float) -> str:
    """A run folder holding ``run``'s newest checkpoint rescaled to ``torque_scale``; returns the checkpoint."""
    cfg, ckpt = load_run_config(run)
    data = rescale_feedforward(cfg, load_checkpoint(ckpt, "cpu"), torque_scale)
    cfg.env.actuator.torque_scale = torque_scale
    return _save_run(cfg, data, out, ckpt)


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


JOINT_DYNAMICS = ["joint_damping", "joint_friction", "joint_armature"]


def _critic_value(state: dict[str, torch.Tensor], obs: torch.Tensor) -> torch.Tensor:
    """The value of rsl-rl's MLP critic (ELU hidden layers, no normalizer) from its state dict."""
    layers = sorted({int(k.split(".")[1]) for k in state if k.endswith(".weight")})
    x = obs
    for i in layers:
        x = torch.nn.functional.linear(x, state[f"mlp.{i}.weight"], state[f"mlp.{i}.bias"])
        x = torch.nn.functional.elu(x) if i != layers[-1] else x
    return x


def test_rewired_critic_values_the_same_states_as_before(tiny_hfplp_run):
    trained, ckpt = load_run_config(tiny_hfplp_run)
    assert trained.train.critic["activation"] == "elu" and not trained.train.critic["obs_normalization"]
    cfg = load_run_config(tiny_hfplp_run)[0]
    cfg.env.observations.privileged = [*trained.env.observations.privileged, *JOINT_DYNAMICS]
    cfg.env.observations.scales["base_lin_vel"] = 0.5 * trained.env.observations.scales["base_lin_vel"]
    data = remap_critic_inputs(trained, cfg, load_checkpoint(ckpt, "cpu"))
    old_obs = make_env(trained, "cpu").get_observations()["critic"]
    new_obs = make_env(cfg, "cpu").get_observations()["critic"]  # the same seed: the same states
    layout = {name: (start, width) for name, start, width in critic_input_layout(cfg)}
    assert new_obs.shape[1] == old_obs.shape[1] + 36
    start = layout["privileged/joint_damping"][0]
    assert new_obs[:, start:].abs().min() > 0.0  # the drawn dynamics are observed: zero weights have work to do
    old_value = _critic_value(load_checkpoint(ckpt, "cpu")["critic_state_dict"], old_obs)
    new_value = _critic_value(data["critic_state_dict"], new_obs)
    torch.testing.assert_close(new_value, old_value, rtol=1e-5, atol=1e-5)
    torch.testing.assert_close(data["actor_state_dict"]["mlp.0.weight"],
                               load_checkpoint(ckpt, "cpu")["actor_state_dict"]["mlp.0.weight"], rtol=0, atol=0)


def test_rewire_refuses_a_critic_of_another_width(tiny_hfplp_run):
    trained, ckpt = load_run_config(tiny_hfplp_run)
    cfg = load_run_config(tiny_hfplp_run)[0]
    cfg.env.observations.privileged = [*trained.env.observations.privileged, "joint_damping"]
    data = load_checkpoint(ckpt, "cpu")
    data["critic_state_dict"]["mlp.0.weight"] = data["critic_state_dict"]["mlp.0.weight"][:, :-3]
    with pytest.raises(ConfigError, match=r"its critic reads \d+ inputs, but the config it was trained with gives \d+"):
        remap_critic_inputs(trained, cfg, data, source="ckpt")


def test_fine_tune_with_the_joint_dynamics_in_the_critic(tiny_hfplp_run, tmp_path, capsys):
    trained = load_run_config(tiny_hfplp_run)[0]
    privileged = [*trained.env.observations.privileged, *JOINT_DYNAMICS]
    args = parse_args(["--task", "hfplp", "--logdir", str(tmp_path), "--fine-tune", tiny_hfplp_run, *TINY,
                       "--max-iterations", "1", "--set", f"env.observations.privileged={privileged!r}".replace("'", '"')])
    summary, _ = train(args)
    assert "re-wired the critic" in capsys.readouterr().out
    critic = load_checkpoint(summary["checkpoint"], "cpu")["critic_state_dict"]["mlp.0.weight"]
    old = load_checkpoint(load_run_config(tiny_hfplp_run)[1], "cpu")["critic_state_dict"]["mlp.0.weight"]
    assert critic.shape[1] == old.shape[1] + 36
    # one small PPO update moves the new columns off zero: the critic can use the joint dynamics
    assert critic[:, old.shape[1]:].abs().max() > 0.0


def test_longer_history_acts_the_same(tiny_hfplp_run, tmp_path):
    cfg, ckpt = load_run_config(tiny_hfplp_run)
    data = extend_history(cfg, 10, load_checkpoint(ckpt, "cpu"))
    cfg.env.observations.history_length = 10
    _save_run(cfg, data, str(tmp_path / "h10"), ckpt)
    assert load_run_config(str(tmp_path / "h10"))[0].env.observations.history_length == 10
    tau_old, q_old = _rollout(tiny_hfplp_run)
    tau_new, q_new = _rollout(str(tmp_path / "h10"))
    assert tau_old.abs().max() > 0.05
    torch.testing.assert_close(tau_new, tau_old, rtol=1e-5, atol=1e-6)
    torch.testing.assert_close(q_new, q_old, rtol=1e-5, atol=1e-6)
    with pytest.raises(ConfigError, match="history_length 3 is shorter than the 10 steps ckpt was trained with"):
        extend_history(cfg, 3, data, source="ckpt")


def test_fine_tune_with_a_longer_history(tiny_hfplp_run, tmp_path, capsys):
    args = parse_args(["--task", "hfplp", "--logdir", str(tmp_path), "--fine-tune", tiny_hfplp_run, *TINY,
                       "--max-iterations", "1", "--set", "env.observations.history_length=8"])
    summary, _ = train(args)
    assert "extended the actor from 5 to 8 history steps" in capsys.readouterr().out
    actor = load_checkpoint(summary["checkpoint"], "cpu")["actor_state_dict"]["mlp.0.weight"]
    old = load_checkpoint(load_run_config(tiny_hfplp_run)[1], "cpu")["actor_state_dict"]["mlp.0.weight"]
    assert actor.shape[1] == old.shape[1] // 5 * 8


def test_longer_history_refuses_an_estimator_actor(tiny_variants):
    cfg, ckpt = load_run_config(tiny_variants["DreamWaQ-FT"])
    with pytest.raises(ConfigError, match="ckpt: its actor reads the history through an estimator"):
        extend_history(cfg, 10, load_checkpoint(ckpt, "cpu"), source="ckpt")


def test_a_pd_fraction_actor_acts_as_the_policy_with_its_actions_re_expressed(tiny_hfplp_run):
    """``reexpress_pd_fraction`` on a history extended by one: in a closed loop that the new actor drives, once its
    history is full, its action is the trained policy's action a (on that policy's own past actions) re-expressed,
    ``M a + S j``: alpha of the PD error left and the rest in tau_ff, the same torque at the trained Kp."""
    from hfplp_newton.deploy import reexpress_targets
    from hfplp_newton.rl.reparam import _observation_layouts, _pd_fraction_maps
    from hfplp_newton.rl.runner import make_runner

    alpha, n = 0.25, 12
    cfg, ckpt = load_run_config(tiny_hfplp_run, nominal_overrides(4, 0))
    trained = load_checkpoint(ckpt, "cpu")
    with pytest.raises(ConfigError, match="history_length=6"):
        reexpress_pd_fraction(cfg, trained, alpha)
    longer = extend_history(cfg, 6, trained)
    cfg.env.observations.history_length = 6
    env = make_env(cfg, "cpu")
    teacher = make_runner(cfg, env, "cpu", verbose=False).alg.actor
    teacher.load_state_dict(longer["actor_state_dict"])
    cfg.train.actor = {**cfg.train.actor, "class_name": PD_FRACTION_MODEL, "pd_fraction": alpha}
    actor = make_runner(cfg, env, "cpu", verbose=False).alg.actor
    full = reexpress_pd_fraction(cfg, longer, alpha)
    actor.load_state_dict(full["actor_state_dict"])
    slim = reexpress_pd_fraction(cfg, {k: v for k, v in longer.items() if k != "critic_state_dict"}, alpha)
    assert "critic_state_dict" not in slim  # an actor-only slim checkpoint: the same actor
    torch.testing.assert_close(slim["actor_state_dict"], full["actor_state_dict"])
    m, skip = _pd_fraction_maps(cfg, alpha, n)
    layout = {name: (start, width) for name, start, width in _observation_layouts(cfg)[0]}
    step, la, jp = sum(w for _, w in layout.values()), layout["last_action"][0], layout["joint_pos"][0]
    obs = env.get_observations()
    frames = obs["policy"].view(4, 6, step)
    # the trained policy's own past actions, oldest first: at the start, what the new actor reads the env's first
    # history as (the oldest frame is read by neither)
    own = torch.zeros(4, 6, 2 * n)
    own[:, 1:] = (frames[:, 1:, la:la + 2 * n] - frames[:, :-1, jp:jp + n] @ skip.T) @ torch.linalg.inv(m).T
    gaps, q_gaps, tau_gaps = [], [], []
    with torch.no_grad():
        for _ in range(14):
            frames = obs["policy"].view(4, 6, step)
            mine = frames.clone()
            mine[:, :, la:la + 2 * n] = own
            a = teacher({**obs, "policy": mine.view(4, -1)})
            expected = a @ m.T + frames[:, -1, jp:jp + n] @ skip.T
            got = actor(obs)
            gaps.append((got - expected).abs().max())
            # in SI units: the re-expressed targets of the trained policy's (q_ref, tau_ff)
            act = env.sim.actuator
            q_ref, tau_ff = act.position_target(a), act.tau_offset + act.cfg.torque_scale * a[:, n:]
            q_obs = env.default_joint_pos + frames[:, -1, jp:jp + n]
            q_ref2, tau_ff2 = reexpress_targets(q_ref, tau_ff, q_obs, alpha, act.cfg.kp)
            q_gaps.append((act.position_target(got) - q_ref2).abs().max())
            tau_gaps.append((act.tau_offset + act.cfg.torque_scale * got[:, n:] - tau_ff2).abs().max())
            own = torch.cat([own[:, 1:], a.unsqueeze(1)], dim=1)
            obs, _, dones, _ = env.step(got)
            assert not dones.any()
    assert max(gaps) < 1e-4 * max(1.0, float(expected.abs().max()))
    assert max(q_gaps) < 1e-5 and max(tau_gaps) < 1e-4  # rad, N·m
    std, std0 = actor.distribution.std_param.detach(), teacher.distribution.std_param.detach()
    torch.testing.assert_close(std[:n], alpha * std0[:n])


def test_fine_tune_into_a_pd_fraction_actor_extends_the_history_first(tiny_hfplp_run, tmp_path, capsys):
    pdf = ["--set", f'train.actor.class_name="{PD_FRACTION_MODEL}"', "--set", "train.actor.pd_fraction=0.25",
           "--set", "train.critic_warmup_iterations=1", "--max-iterations", "1"]
    base = ["--task", "hfplp", "--fine-tune", tiny_hfplp_run, *TINY, *pdf]
    with pytest.raises(ConfigError, match="env.observations.history_length=6"):
        train(parse_args([*base, "--logdir", str(tmp_path / "a")]))
    with pytest.raises(ConfigError, match="pass --fine-tune CHECKPOINT"):
        train(parse_args(["--task", "hfplp", *TINY, *pdf, "--logdir", str(tmp_path / "c")]))
    summary, runner = train(parse_args([*base, "--logdir", str(tmp_path / "b"), "--set",
                                        "env.observations.history_length=6"]))
    out = capsys.readouterr().out
    assert "extended the actor from 5 to 6 history steps" in out and "re-expressed to leave 0.25 of its PD error" in out
    skip = load_checkpoint(summary["checkpoint"], "cpu")["actor_state_dict"]["mlp.skip_weight"]
    assert type(runner.alg.actor).__name__ == "PDFractionMLPModel" and skip.abs().sum() > 0
    jit = torch.jit.script(runner.alg.actor.as_jit())  # what hfplp-export writes
    x = torch.randn(3, skip.shape[1])
    with torch.no_grad():
        torch.testing.assert_close(jit(x), runner.alg.actor.mlp(x))


def test_an_actor_given_the_odometry_acts_the_same_whatever_velocity_it_reads(tiny_hfplp_run, tmp_path):
    """``add_odometry_input``: the three velocity columns enter at zero weight after the history, so the policy's
    actions do not depend on them until a fine-tune teaches it to; the policy as exported takes them last."""
    from hfplp_newton.rl.reparam import add_odometry_input

    cfg, ckpt = load_run_config(tiny_hfplp_run)
    data = add_odometry_input(cfg, load_checkpoint(ckpt, "cpu"), source="ckpt")
    assert "optimizer_state_dict" not in data
    cfg.train.obs_groups["actor"] = ["policy", "odometry"]
    run = str(tmp_path / "odo")
    _save_run(cfg, data, run, ckpt)
    old_cfg, old_ckpt = load_run_config(tiny_hfplp_run, nominal_overrides(4, 0))
    new_cfg, new_ckpt = load_run_config(run, nominal_overrides(4, 0))
    env = make_env(new_cfg, "cpu")
    old, _ = load_policy(old_cfg, old_ckpt, env, "cpu")
    new, runner = load_policy(new_cfg, new_ckpt, env, "cpu")
    obs = env.get_observations()
    with torch.no_grad():
        reference = old(obs)
        assert reference.abs().max() > 0.01  # the policy acts: the check has teeth
        actions = []
        for velocity in (torch.zeros(4, 3), torch.tensor([[1.0, 0.0, 0.0], [-0.5, 0.3, 0.0], [2.0, -1.0, 0.5], [0.1, 0.1, 0.1]])):
            obs["odometry"] = velocity
            actions.append(new(obs))
        torch.testing.assert_close(actions[1], actions[0], rtol=0, atol=0)  # zero weights: the velocity adds nothing
        torch.testing.assert_close(actions[0], reference, rtol=0, atol=1e-6)  # a wider matmul rounds otherwise
        jit = torch.jit.script(runner.alg.actor.as_jit())  # what hfplp-export writes: the history, then the velocity
        torch.testing.assert_close(jit(torch.cat([obs["policy"], obs["odometry"]], dim=-1)), reference, rtol=1e-6, atol=1e-6)


def test_the_odometry_input_refuses_an_actor_that_does_not_read_the_history_alone(tiny_hfplp_run, tiny_variants):
    from hfplp_newton.rl.reparam import add_odometry_input

    cfg, ckpt = load_run_config(tiny_variants["DreamWaQ-FT"])
    with pytest.raises(ConfigError, match="ckpt: its actor reads the history through an estimator"):
        add_odometry_input(cfg, load_checkpoint(ckpt, "cpu"), source="ckpt")
    cfg, ckpt = load_run_config(tiny_hfplp_run)
    cfg.train.obs_groups["actor"] = ["policy", "odometry"]
    with pytest.raises(ConfigError, match=r"ckpt: its actor reads \['policy', 'odometry'\], not \['policy'\]"):
        add_odometry_input(cfg, load_checkpoint(ckpt, "cpu"), source="ckpt")


def test_a_fine_tune_onto_the_pd_split_and_the_odometry_starts_from_the_same_policy(tiny_hfplp_run, tmp_path, capsys):
    """The closing phase with the split and the odometry input (``stage1_closing.sh``) from a plain base: the split
    needs no new weights, the odometry three zero columns; the export's deploy spec asks the loop for the odometry."""
    import json

    from hfplp_newton.tools.export import export

    args = ["--task", "hfplp", "--logdir", str(tmp_path), "--fine-tune", tiny_hfplp_run, *TINY, "--max-iterations", "1",
            "--set", "env.actuator.pd_fraction=0.25", "--set", 'train.obs_groups.actor=["policy", "odometry"]']
    summary, _ = train(parse_args(args))
    out = capsys.readouterr().out
    assert "the motors get 0.25 of the policy's PD error instead of 1" in out
    assert "gave the actor the stance legs' odometry after its history" in out
    actor = load_checkpoint(summary["checkpoint"], "cpu")["actor_state_dict"]["mlp.0.weight"]
    old = load_checkpoint(load_run_config(tiny_hfplp_run)[1], "cpu")["actor_state_dict"]["mlp.0.weight"]
    assert actor.shape[1] == old.shape[1] + 3
    export(summary["run_dir"], str(tmp_path / "exported"), ["jit"])
    spec = json.loads((tmp_path / "exported" / "deploy.json").read_text())
    assert spec["extra_inputs"] == ["stance_odometry"] and len(spec["legs"]) == 4 and spec["pd_fraction"] == 0.25


@pytest.mark.parametrize("axes", ["xy", "x"])
def test_the_speed_loop_acts_as_the_policy_on_the_command_corrected_by_the_speed_error(tiny_hfplp_run, tmp_path, axes):
    """``add_speed_feedback``: the re-wired actor on (command c, odometry v) acts as the actor before it on
    (c + k (c - v), v) in the components ``axes`` (v_x and v_y, or v_x alone), every history frame alike; where v
    reads c it acts as before."""
    from hfplp_newton.rl.policy import load_policy
    from hfplp_newton.rl.reparam import add_odometry_input, add_speed_feedback, policy_step_layout

    cfg, ckpt = load_run_config(tiny_hfplp_run)
    data = add_odometry_input(cfg, load_checkpoint(ckpt, "cpu"), source="ckpt")
    cfg.train.obs_groups["actor"] = ["policy", "odometry"]
    torch.manual_seed(0)
    data["actor_state_dict"]["mlp.0.weight"][:, -3:] = 0.05 * torch.randn(data["actor_state_dict"]["mlp.0.weight"].shape[0], 3)
    plain, looped = str(tmp_path / "plain"), str(tmp_path / "looped")
    _save_run(cfg, data, plain, ckpt)
    _save_run(cfg, add_speed_feedback(cfg, data, 0.8, source="ckpt", axes=axes), looped, ckpt)
    run_cfg, run_ckpt = load_run_config(plain, nominal_overrides(4, 0))
    env = make_env(run_cfg, "cpu")
    before, _ = load_policy(run_cfg, run_ckpt, env, "cpu")
    after, _ = load_policy(*load_run_config(looped, nominal_overrides(4, 0)), env, "cpu")
    (layout, step), history = policy_step_layout(run_cfg), run_cfg.env.observations.history_length
    obs = env.get_observations()
    obs["policy"] = obs["policy"].clone()
    commands = torch.tensor([[1.0, 0.0, 0.0], [0.5, -0.3, 0.2], [-0.4, 0.6, -0.5], [0.0, 0.0, 0.0]])
    velocity = torch.tensor([[1.2, 0.1, 0.0], [0.5, -0.3, 0.0], [0.0, 0.2, 0.1], [0.3, -0.4, 0.0]])
    corrected = obs["policy"].clone()
    for h in range(history):
        at = h * step + layout["velocity_command"][0]
        obs["policy"][:, at:at + 3] = commands
        corrected[:, at:at + 3] = commands
        width = len(axes)  # "xy": v_x and v_y; "x": v_x alone, v_y as commanded
        corrected[:, at:at + width] = commands[:, :width] + 0.8 * (commands[:, :width] - velocity[:, :width])
    obs["odometry"] = velocity
    with torch.no_grad():
        reference = before({**obs, "policy": corrected})
        torch.testing.assert_close(after(obs), reference, rtol=1e-5, atol=1e-5)
        assert (reference - before(obs)).abs().max() > 0.01  # the loop changes the actions: the check has teeth
        torch.testing.assert_close(after(obs)[1], before(obs)[1], rtol=1e-5, atol=1e-5)  # v reads c: as before
    with pytest.raises(ConfigError, match="gain must be a finite number >= 0, got -1"):
        add_speed_feedback(cfg, data, -1.0)
    with pytest.raises(ConfigError, match="axes must be one of \\['xy', 'x', 'y'\\], got 'z'"):
        add_speed_feedback(cfg, data, 1.0, axes="z")
    cfg.train.obs_groups["actor"] = ["policy"]
    with pytest.raises(ConfigError, match="ckpt: its actor reads \\['policy'\\], not"):
        add_speed_feedback(cfg, data, 1.0, source="ckpt")


def test_a_fine_tune_closes_the_speed_loop_once(tiny_hfplp_run, tmp_path, capsys):
    """``train.speed_feedback_gain`` at a fine-tune from a policy without the loop closes it at the start (the
    odometry input first); the run records its gain, so a fine-tune from it keeps it or is refused another, and a run
    from scratch or without the odometry input is refused before it starts."""
    from hfplp_newton.rl.reparam import policy_step_layout

    odometry = ["--set", 'train.obs_groups.actor=["policy", "odometry"]']
    args = ["--task", "hfplp", "--logdir", str(tmp_path), "--fine-tune", tiny_hfplp_run, *TINY, "--max-iterations", "1",
            *odometry, "--set", "train.speed_feedback_gain=1.0"]
    summary, _ = train(parse_args(args))
    assert "closed a speed loop of gain 1 on xy through the odometry input" in capsys.readouterr().out
    cfg, ckpt = load_run_config(summary["run_dir"])
    assert cfg.train.speed_feedback_gain == 1.0
    w = load_checkpoint(ckpt, "cpu")["actor_state_dict"]["mlp.0.weight"]
    layout, step = policy_step_layout(cfg)
    start = layout["velocity_command"][0]
    command_vx = sum(w[:, h * step + start] for h in range(cfg.env.observations.history_length))
    # one PPO iteration later the odometry's v_x column is still -k/(1+k) of the (scaled-up) command columns' sum
    assert torch.nn.functional.cosine_similarity(w[:, -3], -command_vx, dim=0) > 0.99
    again = ["--task", "hfplp", "--logdir", str(tmp_path), "--fine-tune", summary["run_dir"], *TINY, "--max-iterations", "1",
             *odometry]
    with pytest.raises(ConfigError, match="carries a speed loop of gain 1 on xy in its weights"):
        train(parse_args([*again, "--set", "train.speed_feedback_gain=2.0"]))
    with pytest.raises(ConfigError, match="can add the odometry input, not take one away"):  # not a shape error
        train(parse_args(again[:-2]))
    with pytest.raises(ConfigError, match="pass --fine-tune CHECKPOINT"):
        train(parse_args(["--task", "hfplp", "--logdir", str(tmp_path), *TINY, *odometry, "--set", "train.speed_feedback_gain=1"]))
    with pytest.raises(ConfigError, match="closes its loop through the odometry input"):
        train(parse_args(["--task", "hfplp", "--logdir", str(tmp_path), "--fine-tune", tiny_hfplp_run, *TINY,
                          "--set", "train.speed_feedback_gain=1"]))
    with pytest.raises(ConfigError, match="train.speed_feedback_axes must be one of \\['xy', 'x', 'y'\\], got 'xz'"):
        train(parse_args([*args, "--set", "train.speed_feedback_axes=xz"]))
