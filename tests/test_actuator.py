"""The hybrid actuator kernel implements Eq. 6/9 with the motor limits, and the env maps actions."""

import numpy as np
import torch
import warp as wp

from hfplp_newton.kernels import compute_hybrid_torque


def test_kernel_matches_formula_and_limits():
    rng = np.random.default_rng(0)
    worlds, joints, stride_q, stride_qd = 5, 12, 19, 18
    joint_q = rng.uniform(-2, 2, worlds * stride_q).astype(np.float32)
    joint_qd = rng.uniform(-20, 20, worlds * stride_qd).astype(np.float32)
    arrays = {
        "q_ref": rng.uniform(-2, 2, (worlds, joints)),
        "tau_ff": rng.uniform(-30, 30, (worlds, joints)),
        "delta_tau": rng.uniform(-30, 30, (worlds, joints)),
        "kp": rng.uniform(0, 60, (worlds, joints)),
        "kd": rng.uniform(0, 3, (worlds, joints)),
        "m": rng.uniform(0.5, 1.5, (worlds, joints)),
    }
    tau_max = np.tile([23.7, 23.7, 45.43], 4).astype(np.float32)
    joint_f = wp.zeros(worlds * stride_qd, dtype=wp.float32)
    applied = wp.zeros((worlds, joints), dtype=wp.float32)
    limit_substeps = wp.array(np.full((worlds, joints), 5, dtype=np.int32))
    for _ in range(3):  # three substeps with the same inputs
        wp.launch(
            compute_hybrid_torque,
            dim=(worlds, joints),
            inputs=[wp.array(joint_q), wp.array(joint_qd)]
            + [wp.array(arrays[k].astype(np.float32)) for k in ("q_ref", "tau_ff", "delta_tau", "kp", "kd", "m")]
            + [wp.array(tau_max), stride_q, 7, stride_qd, 6],
            outputs=[joint_f, applied, limit_substeps],
            device="cpu",
        )
    q = joint_q.reshape(worlds, stride_q)[:, 7:]
    qd = joint_qd.reshape(worlds, stride_qd)[:, 6:]
    a = arrays
    expected = np.clip(a["m"] * (a["tau_ff"] + a["kp"] * (a["q_ref"] - q) - a["kd"] * qd) + a["delta_tau"], -tau_max, tau_max)
    f = joint_f.numpy().reshape(worlds, stride_qd)
    np.testing.assert_allclose(f[:, 6:], expected, rtol=1e-5, atol=1e-4)
    np.testing.assert_array_equal(f[:, :6], 0.0)  # the free base gets no actuator torque
    np.testing.assert_allclose(applied.numpy(), f[:, 6:])
    assert (np.abs(f[:, 6:]) <= tau_max + 1e-6).all()
    assert (np.abs(expected) == tau_max).any(), "the random inputs should exercise the clamp"
    # the saturation counter adds one per substep exactly where the clamp bound, to what it held
    clamped = np.abs(expected) >= tau_max
    assert 0 < clamped.sum() < clamped.size
    np.testing.assert_array_equal(limit_substeps.numpy(), 5 + 3 * clamped.astype(np.int32))


def test_action_mapping(plane_env):
    env = plane_env
    act = env.sim.actuator
    a = torch.linspace(-1, 1, env.num_actions).repeat(env.num_envs, 1)
    act.apply_actions(a)
    n = act.num_joints
    assert env.num_actions == 24
    torch.testing.assert_close(act.q_ref, act.default_joint_pos + act.cfg.position_scale * a[:, :n])
    torch.testing.assert_close(act.tau_ff, act.tau_offset + act.cfg.torque_scale * a[:, n:])  # zeroed at the stance torques


def test_scene_has_no_motors(plane_env):
    # The hybrid actuator is the only torque source: the USD scene carries no MuJoCo actuators,
    # and Newton's joint-target PD is off.
    assert plane_env.sim.solver.mjw_model.nu == 0
    assert float(plane_env.sim.model.joint_target_ke.numpy().max()) == 0.0
    assert float(plane_env.sim.model.joint_target_kd.numpy().max()) == 0.0
