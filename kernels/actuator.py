"""Hybrid force-position actuator (paper Eq. 6 and Eq. 9), evaluated every physics substep."""

import warp as wp

__all__ = ["compute_hybrid_torque"]


@wp.kernel
def compute_hybrid_torque(
    joint_q: wp.array(dtype=wp.float32),
    joint_qd: wp.array(dtype=wp.float32),
    q_ref: wp.array2d(dtype=wp.float32),
    tau_ff: wp.array2d(dtype=wp.float32),
    delta_tau: wp.array2d(dtype=wp.float32),
    kp: wp.array2d(dtype=wp.float32),
    kd: wp.array2d(dtype=wp.float32),
    motor_strength: wp.array2d(dtype=wp.float32),
    tau_max: wp.array(dtype=wp.float32),
    coord_stride: int,
    coord_offset: int,
    dof_stride: int,
    dof_offset: int,
    joint_f: wp.array(dtype=wp.float32),
    tau_applied: wp.array2d(dtype=wp.float32),
    limit_substeps: wp.array2d(dtype=wp.int32),
):
    """Write the clamped joint torque of every actuated joint into ``joint_f``.

    ``tau = clamp(m * (tau_ff + Kp (q_ref - q) - Kd qd) + delta_tau, -tau_max, tau_max)``

    Args:
        joint_q: Model joint coordinates of all worlds [rad, m].
        joint_qd: Model joint velocities of all worlds [rad/s, m/s].
        q_ref: Joint position targets, shape (worlds, joints) [rad].
        tau_ff: Feed-forward torques, shape (worlds, joints) [N·m].
        delta_tau: Compensation torques of DAAC, shape (worlds, joints) [N·m].
        kp: Proportional gains, shape (worlds, joints) [N·m/rad].
        kd: Derivative gains, shape (worlds, joints) [N·m·s/rad].
        motor_strength: Motor strength factor m (domain randomization), shape (worlds, joints).
        tau_max: Motor torque limit per joint, shape (joints,) [N·m].
        coord_stride: Joint coordinates per world.
        coord_offset: Index of the first actuated coordinate inside a world.
        dof_stride: Joint DOFs per world.
        dof_offset: Index of the first actuated DOF inside a world.
        joint_f: Output generalized forces of all worlds [N·m].
        tau_applied: Output copy of the applied torque, shape (worlds, joints) [N·m].
        limit_substeps: Substeps whose torque was clamped at ``tau_max``, counted up, shape (worlds, joints).
    """
    world, j = wp.tid()
    q = joint_q[world * coord_stride + coord_offset + j]
    dof = world * dof_stride + dof_offset + j
    qd = joint_qd[dof]
    tau_pd = tau_ff[world, j] + kp[world, j] * (q_ref[world, j] - q) - kd[world, j] * qd
    limit = tau_max[j]
    tau = wp.clamp(motor_strength[world, j] * tau_pd + delta_tau[world, j], -limit, limit)
    joint_f[dof] = tau
    tau_applied[world, j] = tau
    if wp.abs(tau) >= limit:
        limit_substeps[world, j] = limit_substeps[world, j] + 1
