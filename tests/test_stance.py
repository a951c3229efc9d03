"""The stance torques hold the default pose, so a feed-forward offset of them carries the stance."""

from __future__ import annotations

import numpy as np
import torch

from .conftest import make_env

NOMINAL = ["env.domain_rand.added_mass=[0.0, 0.0]", "env.domain_rand.com_shift=[0.0, 0.0]",
           "env.domain_rand.motor_strength=[1.0, 1.0]", "env.domain_rand.kp_factor=[1.0, 1.0]",
           "env.domain_rand.kd_factor=[1.0, 1.0]", "env.robot.init_joint_pos_scale=[1.0, 1.0]",
           "env.robot.init_base_vel=0.0", "env.robot.init_yaw=[0.0, 0.0]"]  # fmt: skip


def _pd_error_after_standing(offset: str) -> tuple[float, float]:
    env = make_env(1, overrides=[*NOMINAL, f'env.actuator.feedforward_offset="{offset}"'])
    zero = torch.zeros(1, env.num_actions)
    for _ in range(50):  # 1 s
        env.step(zero)
    err = env.sim.actuator.q_ref - env.joint_pos
    return float(err.square().mean().sqrt()), float(env.base_pos[0, 2])


def test_stance_offset_holds_the_default_pose_with_little_pd_error():
    rms_stance, height_stance = _pd_error_after_standing("stance")
    rms_none, height_none = _pd_error_after_standing("none")
    assert rms_stance < 0.08, rms_stance  # the PD alone needs ~0.4 rad of error to carry the weight
    assert rms_none > 3 * rms_stance
    assert height_stance > height_none  # less sag


def test_stance_torques_balance_gravity_through_the_feet():
    """tau = G_j - Jj^T F with Jb^T F = G_b: the feet carry the whole weight."""
    import mujoco

    from hfplp_newton.stance import stance_torques

    env = make_env(1, overrides=NOMINAL)
    model = env.sim.solver.mj_model
    feet = [(b + 1, env._foot_offset[k].numpy()) for k, b in enumerate(env.sim.layout.foot_bodies)]
    tau = stance_torques(model, env.sim.layout.default_joint_pos, feet)
    assert tau.shape == (12,) and np.isfinite(tau).all()
    # left and right legs mirror each other: hips opposite, thighs and calves equal
    fl, fr, rl, rr = tau.reshape(4, 3)
    np.testing.assert_allclose(fl * [-1, 1, 1], fr, atol=0.05)
    np.testing.assert_allclose(rl * [-1, 1, 1], rr, atol=0.05)
    # larger than the gravity torques of the legs alone (the weight of the base runs through them)
    data = mujoco.MjData(model)
    data.qpos[3], data.qpos[7:19] = 1.0, env.sim.layout.default_joint_pos
    mujoco.mj_forward(model, data)
    assert np.abs(tau).sum() > 3 * np.abs(data.qfrc_bias[6:18]).sum()


def test_feedforward_offset_needs_hybrid_actions():
    import pytest

    from hfplp_newton.config import ConfigError

    with pytest.raises(ConfigError, match="feedforward_offset"):
        make_env(1, task="dreamwaq", overrides=['env.actuator.feedforward_offset="stance"'])
    with pytest.raises(ConfigError, match="feedforward_offset"):
        make_env(1, overrides=['env.actuator.feedforward_offset="gravity"'])


def test_the_stance_offset_is_the_nominal_robots_whatever_the_randomization_draws():
    """The offset is a property of the policy's actuator law: the same for a training env (randomized masses and COMs,
    any seed, any env count), an evaluation and an export. Until 2026-12-25 it was computed on world 0's randomized
    model: it moved by up to 0.96 N·m between them, and the deploy loop left the env by 0.02 m over 2 s."""
    offset = ['env.actuator.feedforward_offset="stance"']
    nominal = make_env(1, overrides=[*NOMINAL, *offset]).sim.actuator.tau_offset.numpy()
    for n, seed in ((1, 0), (3, 7)):
        drawn = make_env(n, overrides=[*offset, f"env.seed={seed}", "env.domain_rand.added_mass=[-1.0, 3.0]",
                                       "env.domain_rand.com_shift=[-0.05, 0.05]"])
        mass = drawn.sim.model.body_mass.numpy()[drawn.sim.layout.base_body]
        assert abs(mass - drawn.sim.nominal_body_mass[drawn.sim.layout.base_body]) > 1e-3  # world 0 was drawn
        np.testing.assert_allclose(drawn.sim.actuator.tau_offset.numpy(), nominal, rtol=0, atol=1e-6)
    # the nominal Go2 is left-right symmetric: its hips' offsets mirror, its thighs' and knees' agree
    fl, fr = nominal[0:3], nominal[3:6]
    np.testing.assert_allclose([fl[0], fl[1], fl[2]], [-fr[0], fr[1], fr[2]], atol=1e-3)
