"""Stage 2: the frozen base stays frozen, delta_tau enters the actuator sum, the DO learns."""

import pytest
import torch

from hfplp_newton.config import ConfigError, load_task
from hfplp_newton.rl.daac import DisturbanceObserver
from hfplp_newton.tools.train import main as train_main
from hfplp_newton.tools.train import parse_args, train

from .conftest import TINY_TRAIN, make_env


def test_daac_training_leaves_the_base_policy_bit_identical(tiny_hfplp_run, tmp_path):
    from hfplp_newton.rl.runner import find_checkpoint, load_checkpoint

    saved = load_checkpoint(find_checkpoint(tiny_hfplp_run), "cpu")["actor_state_dict"]
    args = parse_args(["--task", "hfplp_daac", "--base", tiny_hfplp_run, "--logdir", str(tmp_path), *TINY_TRAIN])
    summary, runner = train(args)
    env = runner.env.env  # RslRlVecEnv -> CompensationEnv
    base = env.base_policy
    for name, tensor in base.state_dict().items():
        assert torch.equal(tensor, saved[name]), f"base parameter {name} changed"
    assert all(not p.requires_grad for p in base.parameters())
    # the DAAC actor: o_daac = [o_t 69, F_ext_hat 3, a_hfp 24] -> delta_tau 12
    actor = runner.alg.get_policy()
    assert actor.mlp[0].in_features == 96 and actor.mlp[-1].out_features == 12
    daac_ckpt = load_checkpoint(summary["checkpoint"], "cpu")
    assert "auxiliary_optimizer_state_dict" in daac_ckpt
    assert any(k.startswith("observer.") for k in daac_ckpt["actor_state_dict"])


def test_daac_run_is_self_contained(tiny_hfplp_run, tmp_path):
    """The run keeps its own copy of the frozen base, so it loads after the stage-1 run is moved away."""
    import json
    import os
    import shutil

    from hfplp_newton.rl.policy import load_run_config
    from hfplp_newton.rl.runner import find_checkpoint, load_checkpoint

    base_run = shutil.copytree(tiny_hfplp_run, tmp_path / "stage1")
    args = parse_args(["--task", "hfplp_daac", "--base", str(base_run), "--logdir", str(tmp_path / "logs"), *TINY_TRAIN,
                       "--max-iterations", "1"])
    summary, _ = train(args)
    with open(os.path.join(summary["run_dir"], "config.json")) as f:
        assert json.load(f)["daac"]["base_checkpoint"] == os.path.join("base", "model_1.pt")
    shutil.rmtree(base_run)
    moved = shutil.move(summary["run_dir"], tmp_path / "moved")
    cfg, _ = load_run_config(str(moved))
    assert cfg.daac.base_checkpoint == os.path.join(str(moved), "base", "model_1.pt")
    copy = load_checkpoint(cfg.daac.base_checkpoint, "cpu")
    original = load_checkpoint(find_checkpoint(tiny_hfplp_run), "cpu")
    assert set(copy) == {"actor_state_dict", "iter", "infos"}  # the frozen base needs its actor alone
    for name, tensor in original["actor_state_dict"].items():
        assert torch.equal(copy["actor_state_dict"][name], tensor)
    resumed, _ = train(parse_args(["--resume", str(moved), *TINY_TRAIN]))
    assert resumed["iterations"] == 2
    # the resumed run still names its base inside itself: it moves again (a run resumed on another machine)
    with open(os.path.join(str(moved), "config.json")) as f:
        assert json.load(f)["daac"]["base_checkpoint"] == os.path.join("base", "model_1.pt")
    again = shutil.move(str(moved), tmp_path / "moved_again")
    assert load_run_config(str(again))[0].daac.base_checkpoint == os.path.join(str(again), "base", "model_1.pt")


def test_daac_without_observer_sees_93_inputs(tiny_hfplp_run, tmp_path):
    args = parse_args(["--task", "hfplp_daac_wo_do", "--base", tiny_hfplp_run, "--logdir", str(tmp_path), *TINY_TRAIN,
                       "--max-iterations", "1"])
    _, runner = train(args)
    actor = runner.alg.get_policy()
    assert actor.observer is None and actor.mlp[0].in_features == 69 + 24


def test_delta_tau_enters_the_actuator_sum_exactly():
    from hfplp_newton.compensation import CompensationEnv

    # a zero base policy with zero gains and tau_ff's zero at 0 N·m leaves tau_hfp = 0, so the applied torque
    # is clamp(delta_tau)
    env = make_env(2, overrides=["env.actuator.kp=0.0", "env.actuator.kd=0.0", 'env.actuator.feedforward_offset="none"',
                                 "env.domain_rand.kp_factor=[1.0, 1.0]",
                                 "env.domain_rand.kd_factor=[1.0, 1.0]", "env.domain_rand.motor_strength=[1.0, 1.0]"])
    zero_base = lambda obs: torch.zeros(2, env.num_actions)  # noqa: E731
    comp = CompensationEnv(env, zero_base, torque_scale=3.0)
    action = torch.linspace(-20.0, 20.0, 12).repeat(2, 1)
    comp.step(action)
    expected = (3.0 * action.clamp(-10.0, 10.0)).clamp(-env.sim.actuator.tau_max, env.sim.actuator.tau_max)
    torch.testing.assert_close(env.sim.actuator.tau_applied, expected)
    assert comp.get_observations()["base_action"].shape == (2, 24)


def test_base_action_follows_each_new_observation_and_observations_are_copies():
    """The base policy acts (as the env's step hook) on the observation the step ends with, and an
    observation handed out stays as it was when the next step rewrites the base-action buffer."""
    from hfplp_newton.compensation import CompensationEnv

    env = make_env(2)
    weight = torch.randn(env.obs["policy"].shape[1], env.num_actions) * 0.05
    base = lambda obs: torch.tanh(obs["policy"] @ weight)  # noqa: E731
    comp = CompensationEnv(env, base, torque_scale=3.0)
    held = []
    for _ in range(3):
        obs, *_ = comp.step(torch.zeros(2, 12))
        torch.testing.assert_close(obs["base_action"], base(env.obs))
        torch.testing.assert_close(comp.get_observations()["base_action"], obs["base_action"])
        held.append((obs["base_action"], obs["base_action"].clone()))
    for kept, at_the_time in held:
        assert torch.equal(kept, at_the_time)
    assert not torch.equal(held[0][1], held[-1][1])  # it did change from step to step
    comp.reset_envs(torch.tensor([1]))
    torch.testing.assert_close(comp.base_action, base(env.obs))


def test_observer_regression_loss_falls_on_a_fixed_batch():
    torch.manual_seed(0)
    observer = DisturbanceObserver(history_dim=345, obs_dim=69)
    history = torch.randn(512, 345)
    w = torch.randn(345, 21) * 0.1
    labels = (history @ w) / observer.label_scale  # labels in SI units, learnable from the history
    opt = torch.optim.Adam(observer.parameters(), lr=1e-3)
    losses = []
    for _ in range(150):
        loss = observer.loss(history, labels)["total"]
        opt.zero_grad()
        loss.backward()
        opt.step()
        losses.append(loss.item())
    assert losses[-1] < 0.3 * losses[0]
    assert observer.external_force(history).shape == (512, 3)


def test_daac_task_without_base_fails_clearly(capsys):
    assert train_main(["--task", "hfplp_daac", "--device", "cpu"]) == 2
    assert "pass --base CHECKPOINT" in capsys.readouterr().err


def test_incompatible_base_is_named(tiny_hfplp_run):
    from hfplp_newton.rl.policy import load_run_config
    from hfplp_newton.tasks import check_base_compatible

    base, _ = load_run_config(tiny_hfplp_run)
    try:
        check_base_compatible(load_task("dreamwaq_daac"), base)
    except ConfigError as err:
        assert "env.actuator.mode" in str(err)
    else:
        raise AssertionError("a DreamWaQ DAAC task must reject an HFPLP base")


def test_only_a_hybrid_base_must_match_the_torque_scale():
    from hfplp_newton.tasks import check_base_compatible

    position_base = load_task("dreamwaq")
    position_base.env.actuator.torque_scale = 5.0  # unused: position actions have no tau_ff
    check_base_compatible(load_task("dreamwaq_daac"), position_base)
    hybrid_base = load_task("hfplp")
    hybrid_base.env.actuator.torque_scale = 5.0
    with pytest.raises(ConfigError, match=r"env.actuator.torque_scale = 5.0 but this task has 1.0; pass --set env.actuator.torque_scale=5.0"):
        check_base_compatible(load_task("hfplp_daac"), hybrid_base)


@pytest.mark.parametrize(
    "key, value, shown",
    [
        # a base whose tau_ff is zeroed at 0 N·m acts on another torque than the tasks' zero at the stance torques
        ("feedforward_offset", "none", "'none' but this task has 'stance'"),
        # a base trained with the PD split in the actuator (checkpoints/hfplp_rough_split) needs the same split
        ("pd_fraction", 0.25, "0.25 but this task has 1.0"),
    ],
)
def test_a_hybrid_base_and_its_task_must_share_the_actuator_law(key, value, shown):
    from hfplp_newton.tasks import check_base_compatible

    base = load_task("hfplp")
    setattr(base.env.actuator, key, value)
    with pytest.raises(ConfigError, match=f"env.actuator.{key} = {shown}"):
        check_base_compatible(load_task("hfplp_daac"), base)
    with pytest.raises(ConfigError, match=f"pass --set env.actuator.{key}={value!r}"):
        check_base_compatible(load_task("hfplp_ft"), base, fine_tune=True)
    task = load_task("hfplp_ft")  # the fine-tune that passes the base's value
    setattr(task.env.actuator, key, value)
    check_base_compatible(task, base, fine_tune=True)


def test_only_the_actor_terms_scales_must_match():
    from hfplp_newton.tasks import check_base_compatible

    base = load_task("hfplp")
    base.env.observations.scales["height_scan"] = 1.0  # a critic-only term: the actor never reads it
    check_base_compatible(load_task("hfplp_daac"), base)
    base.env.observations.scales["joint_vel"] = 0.1  # an actor term: the base would read other inputs
    with pytest.raises(ConfigError, match="env.observations.scales"):
        check_base_compatible(load_task("hfplp_daac"), base)
