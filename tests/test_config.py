"""Configuration loading: task files, inheritance, overrides and clear errors."""

import os

import pytest

from hfplp_newton.config import ConfigError, available_tasks, config_from_dict, load_task, parse_override


def test_tasks_and_inheritance():
    assert {"hfplp", "hfplp_ft", "dreamwaq", "dreamwaq_ft"} <= set(available_tasks())
    dq = load_task("dreamwaq_ft")
    assert dq.env.actuator.mode == "position"  # from dreamwaq
    assert dq.env.disturbance.enabled  # from dreamwaq_ft
    assert dq.env.terrain.kind == "heightfield"  # from hfplp
    assert dq.env.rewards.weights["joint_tracking"] == 0.0
    # a table extends its default: untouched weights survive
    assert dq.env.rewards.weights["tracking_lin_vel"] == 1.0
    assert dq.train.algorithm["class_name"].endswith("AuxiliaryPPO")
    assert dq.train.algorithm["clip_param"] == 0.2


def test_overrides_are_typed():
    cfg = load_task("hfplp", ["env.sim.dt=0.002", "env.terrain.kind=plane", "env.commands.lin_vel_x=[0, 1]"])
    assert cfg.env.sim.dt == 0.002 and cfg.env.terrain.kind == "plane"
    assert cfg.env.commands.lin_vel_x == [0.0, 1.0] and isinstance(cfg.env.commands.lin_vel_x[0], float)
    assert parse_override("a.b=true") == {"a": {"b": True}}


def test_a_task_switching_the_actor_class_drops_the_parents_actor_arguments():
    daac = load_task("dreamwaq_daac")  # extends dreamwaq_ft, whose actor is DreamWaQ's
    assert daac.train.actor["class_name"].endswith("DAACActor")
    assert "latent_dim" not in daac.train.actor and "velocity_group" not in daac.train.actor
    assert daac.train.actor["hidden_dims"] == [512, 256, 128]  # the defaults still fill in
    assert load_task("dreamwaq").train.actor["latent_dim"] == 16


def test_nested_table_override_keeps_its_siblings():
    cfg = load_task("hfplp", ["train.actor.distribution_cfg.init_std=0.7"])
    dist = cfg.train.actor["distribution_cfg"]
    assert dist["init_std"] == 0.7
    assert dist["class_name"] == "GaussianDistribution" and dist["std_type"] == "scalar"


def test_unknown_key_names_the_key_and_suggests():
    with pytest.raises(ConfigError, match=r"unknown config key 'env\.sim\.dtt'.*Did you mean 'env\.sim\.dt'"):
        load_task("hfplp", ["env.sim.dtt=0.01"])
    with pytest.raises(ConfigError, match="unknown config key 'bogus'"):
        config_from_dict({"bogus": 1})


def test_wrong_type_and_task_errors():
    with pytest.raises(ConfigError, match="env.num_envs' expects int, got 'many'"):
        load_task("hfplp", ["env.num_envs=many"])
    with pytest.raises(ConfigError, match="unknown task 'walk'.*hfplp"):
        load_task("walk")
    with pytest.raises(ConfigError, match="not of the form"):
        load_task("hfplp", ["env.sim.dt"])


def test_bad_values_name_their_key():
    from .conftest import make_env

    for override, key in (
        ("env.robot.init_yaw=[1.0, 0.0]", "env.robot.init_yaw"),
        ("env.disturbance.duration_s=[0.0, 1.0]", "env.disturbance.duration_s"),
        ("env.actuator.mode='torque'", "env.actuator.mode"),
        ("env.terrain.kind='lava'", "env.terrain.kind"),
        ("env.robot.foot_shapes=['XX']", "env.robot.foot_shapes"),
        ("env.observations.policy=['joint_acc']", "env.observations.policy"),
        ("env.rewards.weights={spin = 1.0}", "env.rewards.weights"),
    ):
        with pytest.raises(ConfigError, match=key.replace(".", r"\.")):
            make_env(1, overrides=[override])


@pytest.mark.parametrize("task", ["hfplp", "hfplp_ft", "dreamwaq", "dreamwaq_ft", "hfplp_daac", "dreamwaq_daac"])
def test_every_task_gives_each_action_the_same_kl_and_action_rate_budget(task):
    """A diagonal Gaussian's KL and the action-rate penalty both sum over the actions, so their
    per-action budget must not depend on how many actions a task has (24 for HFPLP, 12 otherwise)."""
    from hfplp_newton.actuator import ACTION_MODES

    cfg = load_task(task)
    env_actions = 12 * ACTION_MODES[cfg.env.actuator.mode]  # what the action-rate term sees (a DAAC's base)
    policy_actions = 12 if cfg.train.actor.get("class_name", "").endswith("DAACActor") else env_actions
    algorithm = cfg.train.algorithm
    assert algorithm["desired_kl"] / policy_actions == pytest.approx(0.01 / 12)
    assert algorithm["entropy_coef"] * policy_actions == pytest.approx(0.01 * 12)
    assert cfg.env.rewards.weights["action_rate"] * env_actions == pytest.approx(-0.01 * 12)


@pytest.mark.parametrize("task", ["hfplp", "dreamwaq", "hfplp_ft", "dreamwaq_ft", "hfplp_daac", "hfplp_daac_wo_do", "dreamwaq_daac"])
def test_the_task_files_are_the_paper_protocol(task):
    """tools/experiments/paper_protocol.sh spells out what the task files default to: its arguments change nothing."""
    import subprocess

    from hfplp_newton.config import config_to_dict

    script = os.path.join(os.path.dirname(__file__), "..", "tools", "experiments", "paper_protocol.sh")
    out = subprocess.run(["bash", "-c", f'. "{script}"; paper_args {task}'], capture_output=True, text=True, check=True).stdout
    args = out.split()  # as the scripts' $(paper_args ...) splits: the quotes stay in the values
    sets = [args[i + 1] for i in range(len(args)) if args[i] == "--set"]
    assert len(sets) == (8 if task.startswith("hfplp") else 4)
    assert config_to_dict(load_task(task, sets)) == config_to_dict(load_task(task))
