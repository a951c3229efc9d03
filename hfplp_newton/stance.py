"""The joint torques that hold the default stance: a static equilibrium of the robot on its four feet.

HFPLP's feed-forward torque is meant to carry the stance (paper Sec. IV-A: "stance legs are more
concerned with feedforward torques to counteract gravity"). These torques are the natural zero of
that action, as the default pose is the zero of q_ref: ``tau_ff = tau_stance + s * a``
(``env.actuator.feedforward_offset = "stance"``).
"""

from __future__ import annotations

import numpy as np

__all__ = ["stance_torques"]


def stance_torques(
    mj_model, joint_pos: np.ndarray, feet: list[tuple[int, np.ndarray]], base_height: float = 0.3, friction_weight: float = 0.01
) -> np.ndarray:
    """Joint torques [N·m] that hold the robot still at ``joint_pos`` with its weight on ``feet``.

    Static equilibrium with the velocities and accelerations zero: ``G(q) = S^T tau + J_c^T F``. Four
    feet make it statically indeterminate (the feet can push against each other through friction),
    so the feet forces ``F`` are those that balance the floating base with the smallest joint
    torques, ``min |tau|^2 + w |F_xy|^2``; the small tangential weight ``w`` keeps the friction the
    solution leans on moderate. On the Go2 at its default pose this holds the stance with an rms PD
    error of 0.04 rad (0.4 rad with the PD alone).

    Args:
        mj_model: A MuJoCo ``MjModel`` whose first joint is the robot's free base, followed by its
            actuated hinges in ``joint_pos`` order (Newton's ``SolverMuJoCo.mj_model``); any props'
            joints after them are held at zero and ignored.
        joint_pos: The stance's joint positions, shape (joints,) [rad].
        feet: For each foot, the MuJoCo body index it sits on and the contact point in that body's
            frame [m].
        base_height: Base height for the kinematics [m] (gravity torques do not depend on it).

    Returns:
        Torques per actuated joint, shape (joints,), in the sign of the actuator (``joint_f``).
    """
    import mujoco

    nj = len(joint_pos)
    if mj_model.nv < 6 + nj:
        raise ValueError(f"stance_torques needs a model with the robot's {6 + nj} DOFs first, got {mj_model.nv} DOFs")
    data = mujoco.MjData(mj_model)
    data.qpos[:] = 0.0
    data.qpos[2] = base_height
    data.qpos[3] = 1.0  # identity quaternion (w first in MuJoCo)
    data.qpos[7 : 7 + nj] = joint_pos
    data.qvel[:] = 0.0
    mujoco.mj_forward(mj_model, data)
    gravity = data.qfrc_bias[: 6 + nj].copy()  # with qvel = 0 only gravity remains
    jac = np.zeros((3 * len(feet), 6 + nj))
    jacp = np.zeros((3, mj_model.nv))
    for k, (body, offset) in enumerate(feet):
        point = data.xpos[body] + data.xmat[body].reshape(3, 3) @ np.asarray(offset, dtype=float)
        mujoco.mj_jac(mj_model, data, jacp, None, point, body)
        jac[3 * k : 3 * k + 3] = jacp[:, : 6 + nj]
    jb, jj = jac[:, :6], jac[:, 6:]
    tangential = np.diag(np.tile([friction_weight, friction_weight, 0.0], len(feet)))
    # KKT system of: min |G_j - Jj^T F|^2 + F^T W F  subject to  Jb^T F = G_b (the base in balance)
    kkt = np.block([[jj @ jj.T + tangential, jb], [jb.T, np.zeros((6, 6))]])
    rhs = np.concatenate([jj @ gravity[6:], gravity[:6]])
    forces = np.linalg.solve(kkt, rhs)[: 3 * len(feet)]
    return (gravity[6:] - jj.T @ forces).astype(np.float32)
