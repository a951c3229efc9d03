"""The observation groups (hfplp_newton.mdp.observation_groups): a bad config is refused by name, the policy history
rolls and restarts at a reset, the policy frame's noise stays within its scaled bound, the critic and the labels see
no noise."""

from types import SimpleNamespace

import pytest
import torch

from hfplp_newton.config import ConfigError, ObsCfg
from hfplp_newton.mdp.observation_groups import ObservationGroups


def _groups(**changes):
    cfg = ObsCfg(policy=["base_ang_vel", "projected_gravity"], privileged=["base_lin_vel"], labels=["base_lin_acc"],
                 history_length=3, scales={"base_ang_vel": 0.25, "base_lin_vel": 2.0}, noise={"base_ang_vel": 0.2})
    for key, value in changes.items():
        setattr(cfg, key, value)
    return ObservationGroups(cfg, torch.device("cpu"), torch.Generator().manual_seed(0))


def _env(step: float, n: int = 2):
    full = lambda v: torch.full((n, 3), v)  # noqa: E731
    return SimpleNamespace(base_ang_vel=full(step), projected_gravity=full(-1.0), base_lin_vel=full(0.5),
                           base_lin_acc=full(7.0))


@pytest.mark.parametrize(
    ("changes", "named"),
    [({"policy": ["base_ang_vel", "gyro"]}, "gyro"), ({"scales": {"joint_speed": 1.0}}, "joint_speed"),
     ({"labels": ["force"]}, "force"), ({"history_length": 0}, "got 0")],
)
def test_a_bad_observation_config_is_refused_by_name(changes, named):
    with pytest.raises(ConfigError, match=named):
        _groups(**changes)


def test_the_history_rolls_restarts_at_a_reset_and_only_the_policy_frame_is_noisy():
    groups = _groups()
    obs, history, noise = groups.compute(_env(1.0), None, torch.ones(2, dtype=torch.bool))
    assert history.shape == (2, 3, 6) and obs["policy"].shape == (2, 18)
    assert torch.equal(history[:, 0], history[:, 2])  # the first frame fills the history
    # gyro noise of 0.2 rad/s at scale 0.25 stays within 0.05; gravity carries none
    assert 0 < noise[:, :3].abs().max() <= 0.05 + 1e-7 and torch.equal(noise[:, 3:], torch.zeros(2, 3))
    torch.testing.assert_close(obs["proprio"], torch.tensor([[0.25] * 3 + [-1.0] * 3] * 2))
    torch.testing.assert_close(obs["critic"], torch.cat([obs["proprio"], torch.full((2, 3), 1.0)], dim=1))
    torch.testing.assert_close(obs["labels"], torch.full((2, 3), 7.0))  # SI units, unscaled
    assert torch.equal(obs["policy"][:, 12:] - obs["proprio"], noise)  # the newest frame is the noisy one

    obs, rolled, _ = groups.compute(_env(2.0), history, torch.tensor([False, True]))
    assert torch.equal(rolled[0, :2], history[0, 1:])  # env 0 rolls: its oldest frame dropped
    assert (rolled[0, 2, :3] - 0.5).abs().max() <= 0.05 + 1e-7  # and its newest is this step's
    assert torch.equal(rolled[1, 0], rolled[1, 2])  # env 1 restarted: its new frame fills the history


def test_the_layout_names_each_term_of_one_frame():
    groups = _groups()
    env = _env(1.0)
    assert groups.layout(env) == [("base_ang_vel", 0, 3), ("projected_gravity", 3, 3)]
    assert groups.layout(env, "privileged") == [("base_lin_vel", 0, 3)]
    with pytest.raises(ConfigError, match="'labels'"):
        groups.layout(env, "labels")


def test_the_newest_frame_term_is_what_the_policy_saw_in_the_terms_own_units():
    groups = _groups()
    env = _env(1.0)
    _, history, noise = groups.compute(env, None, torch.ones(2, dtype=torch.bool))
    _, history, noise = groups.compute(_env(2.0), history, torch.zeros(2, dtype=torch.bool))
    seen = groups.newest_frame_term(env, history, "base_ang_vel")
    torch.testing.assert_close(seen, torch.full((2, 3), 2.0) + noise[:, :3] / 0.25)  # this step's, noise included
    assert 0 < (seen - 2.0).abs().max() <= 0.2 + 1e-6
    torch.testing.assert_close(groups.newest_frame_term(env, history, "projected_gravity"), torch.full((2, 3), -1.0))
    with pytest.raises(ConfigError, match="no joint_pos term"):
        groups.newest_frame_term(env, history, "joint_pos")
