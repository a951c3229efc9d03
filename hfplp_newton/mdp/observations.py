"""Observation terms, one function each: ``(env) -> Tensor (envs, k)`` in SI units, before scaling.

The env applies each term's scale and noise from ``ObsCfg``. Frames: "base" is the robot's body
frame; world-frame quantities say so.
"""

from __future__ import annotations

import torch

from ..math import quat_rotate_inv

__all__ = ["OBSERVATION_TERMS"]


def base_lin_vel(env) -> torch.Tensor:
    """Base COM linear velocity, base frame [m/s] (privileged: not measured on the robot)."""
    return env.base_lin_vel


def base_ang_vel(env) -> torch.Tensor:
    """Base angular velocity, base frame [rad/s] (the IMU gyro)."""
    return env.base_ang_vel


def projected_gravity(env) -> torch.Tensor:
    """Unit gravity direction in the base frame."""
    return env.projected_gravity


def velocity_command(env) -> torch.Tensor:
    """Commanded (v_x, v_y, yaw rate) [m/s, m/s, rad/s]."""
    return env.commands


def joint_pos(env) -> torch.Tensor:
    """Joint positions relative to the default pose [rad]."""
    return env.joint_pos - env.default_joint_pos


def joint_vel(env) -> torch.Tensor:
    return env.joint_vel


def joint_torque(env) -> torch.Tensor:
    """Torque the actuator applied in the last substep [N·m]."""
    return env.sim.actuator.tau_applied


def last_action(env) -> torch.Tensor:
    """The action of the previous policy step (a_{t-1} for the next decision)."""
    return env.actions


def height_scan(env) -> torch.Tensor:
    """Base height above each scan point, minus the nominal base height, clipped to +-1 m."""
    return (env.base_pos[:, 2:3] - env.height_scan_values - env.cfg.rewards.base_height_target).clamp(-1.0, 1.0)


def foot_contact(env) -> torch.Tensor:
    """1 for each foot in contact (normal force above 1 N), else 0."""
    return env.foot_contact.float()


def foot_clearance(env) -> torch.Tensor:
    """Height of each foot above the terrain under it [m]."""
    return env.foot_height


def external_force(env) -> torch.Tensor:
    """F_ext in the base frame [N]: applied base force plus payload weight."""
    return env.external_force_base


def joint_damping(env) -> torch.Tensor:
    """Each leg joint's viscous damping, as domain randomization drew it [N·m·s/rad] (privileged)."""
    return env.sim.joint_damping


def joint_friction(env) -> torch.Tensor:
    """Each leg joint's friction loss, as domain randomization drew it [N·m] (privileged)."""
    return env.sim.joint_friction


def joint_armature(env) -> torch.Tensor:
    """Each leg joint's armature (reflected rotor inertia), as drawn [kg·m^2] (privileged)."""
    return env.sim.joint_armature


def base_lin_acc(env) -> torch.Tensor:
    """Base linear acceleration, base frame, finite difference over one policy step [m/s^2]."""
    return env.base_lin_acc


def base_ang_acc(env) -> torch.Tensor:
    """Base angular acceleration, base frame, finite difference over one policy step [rad/s^2]."""
    return env.base_ang_acc


def foot_contact_forces(env) -> torch.Tensor:
    """Contact force on each foot in the base frame [N], flattened (envs, 3 * feet)."""
    forces = env.sim.foot_contact_force
    q = env.base_quat.unsqueeze(1).expand(-1, forces.shape[1], -1)
    return quat_rotate_inv(q, forces).reshape(forces.shape[0], -1)


OBSERVATION_TERMS = {
    f.__name__: f
    for f in (
        base_lin_vel,
        base_ang_vel,
        projected_gravity,
        velocity_command,
        joint_pos,
        joint_vel,
        joint_torque,
        last_action,
        height_scan,
        foot_contact,
        foot_clearance,
        external_force,
        joint_damping,
        joint_friction,
        joint_armature,
        base_lin_acc,
        base_ang_acc,
        foot_contact_forces,
    )
}
