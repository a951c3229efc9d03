"""Leg odometry: the env's (hfplp_newton/mdp/odometry.py, torch, from Newton's bodies) against the deploy loop's
(hfplp_newton/leg_kinematics.py, numpy, from the joint encoders, gyro and the exported legs)."""

import numpy as np
import pytest
import torch

from .conftest import make_env
from hfplp_newton.leg_kinematics import leg_velocities, stance_velocity
from hfplp_newton.mdp.odometry import stance_average


@pytest.fixture(scope="module")
def stepping_env():
    """A 3-world DreamWaQ env after 25 steps of random actions (feet in and out of contact, bodies spinning)."""
    env = make_env(3, "dreamwaq", ["env.disturbance.enabled=false"])
    env.reset()
    g = torch.Generator().manual_seed(0)
    for _ in range(25):
        obs, _, _, _ = env.step(torch.randn(env.num_envs, env.num_actions, generator=g))
    return env, obs


def test_each_legs_estimate_is_the_same_from_newtons_bodies_and_from_the_deploy_loops_kinematics(stepping_env):
    """The env takes the legs' pose from Newton's bodies, the deploy loop from its forward kinematics of the joint
    positions over the exported legs: the same estimate."""
    env, _ = stepping_env
    torch_legs = env.leg_odometry.leg_velocities(env.sim.body_q, env.foot_pos, env.joint_vel, env.base_ang_vel).numpy()
    for i in range(env.num_envs):
        numpy_legs = leg_velocities(env.leg_odometry.chains, env.joint_pos[i].numpy(), env.joint_vel[i].numpy(),
                                    env.base_ang_vel[i].numpy(), env.projected_gravity[i].numpy())
        np.testing.assert_allclose(numpy_legs, torch_legs[i], rtol=0.0, atol=2e-5)
    assert np.abs(torch_legs).max() > 0.3  # the legs were moving: the check is not of zeros


def test_the_env_odometry_carries_the_noise_of_the_policy_frame(stepping_env):
    """obs["odometry"] is what the deploy loop computes from the noisy frame's joint rates and gyro (with the true
    joint positions and gravity: the env leaves their noise out of the kinematics) over the feet in contact."""
    env, obs = stepping_env
    cols = {name: slice(start, start + width) for name, start, width in env.observation_layout()}
    frame = obs["policy"][:, -obs["proprio"].shape[1]:]
    scales = env.cfg.observations.scales
    qd = frame[:, cols["joint_vel"]] / scales["joint_vel"]
    gyro = frame[:, cols["base_ang_vel"]] / scales["base_ang_vel"]
    assert (qd - env.joint_vel).abs().max() > 0.5  # the frame is noisy
    for i in range(env.num_envs):
        expected = stance_velocity(env.leg_odometry.chains, env.joint_pos[i].numpy(), qd[i].numpy(), gyro[i].numpy(),
                                   env.projected_gravity[i].numpy(), env.foot_contact[i].numpy())
        np.testing.assert_allclose(obs["odometry"][i].numpy(), expected, rtol=0.0, atol=1e-4)


def test_the_stance_average_takes_the_feet_in_contact_or_all_when_none_is():
    legs = torch.tensor([[[1.0, 0.0, 0.0], [3.0, 0.0, 0.0], [5.0, 1.0, 0.0], [7.0, 0.0, 0.0]]]).repeat(2, 1, 1)
    contact = torch.tensor([[True, False, True, False], [False, False, False, False]])
    torch.testing.assert_close(stance_average(legs, contact), torch.tensor([[3.0, 0.5, 0.0], [4.0, 0.25, 0.0]]))


def test_the_env_odometry_counts_a_foot_as_standing_above_its_own_contact_force(stepping_env):
    """``env.observations.odometry_contact_force`` moves the odometry's stance flag alone: the estimate averages the
    legs whose vertical foot force exceeds it (the rewards' foot_contact keeps 1 N)."""
    from hfplp_newton.mdp.odometry import LegOdometry

    env, _ = stepping_env
    force = env.sim.foot_contact_force[..., 2]
    threshold = float(force[force > 1.0].median())  # some standing feet fall below it, some stay above
    legs = env.leg_odometry.leg_velocities(env.sim.body_q, env.foot_pos, env.joint_vel, env.base_ang_vel)
    noise = torch.zeros(env.num_envs, sum(w for _, _, w in env.observation_layout()))
    default = env.leg_odometry.contact_force
    try:
        env.leg_odometry.contact_force = threshold
        strict = env.leg_odometry.policy_frame_estimate(env, noise)
    finally:
        env.leg_odometry.contact_force = default
    torch.testing.assert_close(strict, stance_average(legs, force > threshold))
    assert not torch.allclose(strict, stance_average(legs, env.foot_contact))  # the flag moved the estimate
    assert ((force > 1.0) != env.foot_contact).sum() == 0
    with pytest.raises(ValueError, match="above 0 N, got 0.0"):
        LegOdometry(None, None, None, None, contact_force=0.0)


def _odometry_side_by_side(setting: str, steps: int, seed: int, command=None):
    """Two 2-world DreamWaQ envs, one with ``setting``, driven by the same random actions from a reset (and the same
    fixed ``command``, if given): (the plain env, its odometry observations, the other's), the reset's first. No env
    may reset on the way, so every step counts."""
    overrides = ["env.disturbance.enabled=false"]
    plain, other = make_env(2, "dreamwaq", overrides), make_env(2, "dreamwaq", [*overrides, setting])
    if command is not None:
        for env in (plain, other):
            env.commands_manager.set_fixed(torch.tensor(command))
    ours, theirs = [plain.reset()["odometry"].clone()], [other.reset()["odometry"].clone()]
    g = torch.Generator().manual_seed(seed)
    for _ in range(steps):
        a = torch.randn(2, plain.num_actions, generator=g)
        ours.append(plain.step(a)[0]["odometry"].clone())
        theirs.append(other.step(a)[0]["odometry"].clone())
        assert not plain.reset_buf.any()
    return plain, ours, theirs


def test_the_odometry_averaged_over_frames_is_the_mean_of_the_last_single_frame_estimates():
    """``env.observations.odometry_frames = 3``: the observation is the mean of the last three one-frame estimates
    of the same rollout (an env just reset averages the frames since its reset); the physics and the noise are
    untouched by it, so a one-frame env driven by the same actions gives those estimates."""
    overrides = ["env.disturbance.enabled=false"]
    _, one, three = _odometry_side_by_side("env.observations.odometry_frames=3", steps=8, seed=0)
    torch.testing.assert_close(three[0], one[0])  # right after the reset: that frame alone
    torch.testing.assert_close(three[1], (one[0] + one[1]) / 2)
    for t in range(2, 9):
        torch.testing.assert_close(three[t], (one[t - 2] + one[t - 1] + one[t]) / 3, rtol=0.0, atol=1e-5)
    assert (torch.stack(one[2:]) - torch.stack(three[2:])).abs().max() > 1e-3  # the averaging changed it
    with pytest.raises(ValueError, match="odometry_frames must be a whole number of frames >= 1, got 0"):
        make_env(1, "dreamwaq", [*overrides, "env.observations.odometry_frames=0"])


def test_the_odometry_faded_in_is_the_command_at_the_reset_and_the_estimate_after_the_fade():
    """``env.observations.odometry_fade_in_s = T``: the same rollout's one-frame estimate v blended in from the
    command c as c + s (v - c) in x and y, s = t / T (t since the reset), and v itself from T on; v_z as measured."""
    overrides = ["env.disturbance.enabled=false"]
    fade = 4 * 0.02  # four policy steps
    plain, one, blended = _odometry_side_by_side(f"env.observations.odometry_fade_in_s={fade}", steps=6, seed=1,
                                                 command=[0.8, -0.3, 0.0])
    assert plain.dt == pytest.approx(0.02)
    command = plain.commands[:, :2]
    for t, (v, got) in enumerate(zip(one, blended)):
        share = min(t / 4, 1.0)
        torch.testing.assert_close(got[:, :2], command + share * (v[:, :2] - command), rtol=0.0, atol=1e-6)
        torch.testing.assert_close(got[:, 2], v[:, 2], rtol=0.0, atol=0.0)
    assert (one[1][:, :2] - blended[1][:, :2]).abs().max() > 1e-3  # the fade changed the early frames
    with pytest.raises(ValueError, match="odometry_fade_in_s must be a finite number of seconds >= 0, got -1"):
        make_env(1, "dreamwaq", [*overrides, "env.observations.odometry_fade_in_s=-1"])


def test_the_fade_in_blends_numpy_and_torch_alike():
    """``leg_kinematics.fade_in``, the env's (torch, one time per env) and the deploy loop's (numpy, one time)."""
    from hfplp_newton.leg_kinematics import fade_in

    v, c = np.array([1.4, 0.2, -0.1]), np.array([1.0, 0.0])
    assert np.allclose(fade_in(v, c, 0.0, 1.0), [1.0, 0.0, -0.1])
    assert np.allclose(fade_in(v, c, 0.25, 1.0), [1.1, 0.05, -0.1])
    assert np.allclose(fade_in(v, c, 3.0, 1.0), v)
    rows = torch.tensor([[1.4, 0.2, -0.1], [0.6, -0.2, 0.3]])
    got = fade_in(rows, torch.tensor([[1.0, 0.0], [1.0, 0.0]]), torch.tensor([0.25, 2.0]), 1.0)
    torch.testing.assert_close(got, torch.tensor([[1.1, 0.05, -0.1], [0.6, -0.2, 0.3]]))
    assert rows[0, 0] == 1.4  # a new array: the estimate is not changed in place
