"""The velocity-feed tool (tools/experiments/velocity_feed.py): the velocity it feeds is what DreamWaQ's actor acts
on, and its feed names parse into what they say."""

import sys

from types import SimpleNamespace

import numpy as np
import pytest
import torch

from .conftest import EXPERIMENTS, load_experiment

sys.path.insert(0, EXPERIMENTS)  # velocity_feed imports estimator_capacity, a script beside it
velocity_feed = load_experiment("velocity_feed")
import estimator_capacity  # noqa: E402


def test_feeds_replace_only_what_they_name():
    estimate = torch.tensor([[0.5, 0.1, 0.0], [1.0, -0.2, 0.1]])
    true = torch.tensor([[0.7, 0.0, 0.0], [1.3, 0.0, 0.0]])
    env = SimpleNamespace(base_lin_vel=true)
    assert velocity_feed.feed_function("cenet") is None
    torch.testing.assert_close(velocity_feed.feed_function("true")(estimate, env, {}), true)
    fed = velocity_feed.feed_function("offset:-0.3")(estimate, env, {})
    torch.testing.assert_close(fed, estimate - torch.tensor([0.3, 0.0, 0.0]))
    fed = velocity_feed.feed_function("const:2")(estimate, env, {})
    torch.testing.assert_close(fed[:, 0], torch.tensor([2.0, 2.0]))
    torch.testing.assert_close(fed[:, 1:], estimate[:, 1:])
    assert estimate[0, 0] == 0.5  # the estimate itself is left alone


def test_the_odometry_feeds_read_the_env_odometry_and_low_pass_it():
    velocity = torch.tensor([[1.0, 0.0, 0.0]])
    env = SimpleNamespace(dt=0.02)
    raw = velocity_feed.feed_function("odometry_noisy")
    torch.testing.assert_close(raw(torch.zeros(1, 3), env, {"odometry": velocity}), velocity)
    smooth = velocity_feed.feed_function("odometry_noisy:0.02")  # half way to the new value each step
    torch.testing.assert_close(smooth(torch.zeros(1, 3), env, {"odometry": velocity}), velocity)  # starts there
    torch.testing.assert_close(smooth(torch.zeros(1, 3), env, {"odometry": 3 * velocity}), 2 * velocity)


def test_the_exact_odometry_feed_reads_the_base_velocity_once_the_feet_stand(tiny_variants):
    """The stance legs' exact odometry is the base velocity less the feet's slip: after the drop of the reset (the
    first 10 steps of a 20-step walk of the tiny DreamWaQ) it follows the true velocity, and it is what the actor
    is fed."""
    run = tiny_variants["DreamWaQ-FT"]
    walk = estimator_capacity.collect(run, ["env.num_envs=2"], 20, command=1.0, cenet=True,
                                      feed=velocity_feed.feed_function("odometry"))
    assert np.abs(walk["fed"][10:] - walk["velocity"][10:]).mean() < 0.05
    assert np.abs(walk["cenet"][10:] - walk["velocity"][10:]).mean() > 0.05  # CENet's (untrained) estimate does not


@pytest.mark.parametrize("bad", ["oracle", "offset:", "const:x", "offset:nan", "odometry:-1", "odometry_noisy:x"])
def test_a_bad_feed_is_named(bad):
    with pytest.raises(ValueError, match=repr(bad)):
        velocity_feed.parse_feeds(f"cenet,{bad}")


def test_the_fed_estimator_keeps_the_latent_and_carries_the_fed_velocity():
    from hfplp_newton.rl.models import CENet

    torch.manual_seed(0)
    cenet = CENet(history_dim=20, obs_dim=4, latent_dim=5)
    history = torch.randn(3, 20)
    fed = estimator_capacity.fed_estimator(cenet, lambda estimate: estimate * 0 + 7.0)(history)
    code = cenet(history)
    assert torch.all(fed[:, :3] == 7.0)
    torch.testing.assert_close(fed[:, 3:], code[:, 3:])


def test_the_actor_walks_on_the_velocity_it_is_fed(tiny_variants):
    run = tiny_variants["DreamWaQ-FT"]
    walks = {v: estimator_capacity.collect(run, ["env.num_envs=2"], 15, command=1.0, cenet=True,
                                           feed=velocity_feed.feed_function(f"const:{v}")) for v in (-3.0, 3.0)}
    assert np.all(walks[3.0]["fed"][:, :, 0] == 3.0)
    np.testing.assert_array_equal(walks[3.0]["fed"][:, :, 1:], walks[3.0]["cenet"][:, :, 1:])
    assert not np.allclose(walks[-3.0]["velocity"], walks[3.0]["velocity"])  # the feed reaches the actions


def test_an_actor_without_cenet_cannot_be_fed(tiny_variants):
    with pytest.raises(ValueError, match="no CENet"):
        estimator_capacity.collect(tiny_variants["HFPLP-FT"], ["env.num_envs=2"], 2, feed=velocity_feed.feed_function("true"))
