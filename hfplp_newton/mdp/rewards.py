"""Reward terms, one function each: ``(env, **params) -> Tensor (envs,)``.

DreamWaQ's set (Nahrendra et al. 2023) plus HFPLP's joint tracking term (paper Sec. IV-C-1).
Weights live in ``RewardCfg.weights``; keyword parameters are filled from ``RewardCfg`` fields of the
same name. The env multiplies every term by its weight and the policy dt.
"""

from __future__ import annotations

import torch

__all__ = ["REWARD_TERMS", "advance_air_time"]


def advance_air_time(
    air_time: torch.Tensor, last_contact: torch.Tensor, contact: torch.Tensor, dt: float
) -> tuple[torch.Tensor, torch.Tensor, torch.Tensor]:
    """One policy step of per-foot swing timing (legged_gym's feet air time).

    Args:
        air_time: (envs, feet) seconds since each foot last touched down.
        last_contact, contact: (envs, feet) contact flags of the previous and this step.
        dt: Policy step [s].

    Returns:
        The new air time (zero on contact), the touch-down flags (first contact after a swing,
        judged on contact or last contact to ride out one-step flicker), and the swing duration that
        each touch-down ended [s].
    """
    touching = contact | last_contact
    air_time = air_time + dt
    touchdown = touching & (air_time > dt)
    swing = air_time * touchdown
    return air_time * ~touching, touchdown, swing


def tracking_lin_vel(env, tracking_sigma: float) -> torch.Tensor:
    """exp(-|v*_xy - v_xy|^2 / sigma), base frame."""
    err = (env.commands[:, :2] - env.base_lin_vel[:, :2]).square().sum(dim=1)
    return torch.exp(-err / tracking_sigma)


def tracking_ang_vel(env, tracking_sigma: float) -> torch.Tensor:
    """exp(-(w*_yaw - w_yaw)^2 / sigma)."""
    err = (env.commands[:, 2] - env.base_ang_vel[:, 2]).square()
    return torch.exp(-err / tracking_sigma)


def lin_vel_z(env) -> torch.Tensor:
    return env.base_lin_vel[:, 2].square()


def ang_vel_xy(env) -> torch.Tensor:
    return env.base_ang_vel[:, :2].square().sum(dim=1)


def orientation(env) -> torch.Tensor:
    """|g_xy|^2: zero when the base is level."""
    return env.projected_gravity[:, :2].square().sum(dim=1)


def dof_acc(env) -> torch.Tensor:
    return ((env.joint_vel - env.last_joint_vel) / env.dt).square().sum(dim=1)


def base_height(env, base_height_target: float) -> torch.Tensor:
    """(h* - h)^2 with h the base height above the mean terrain height under the scan."""
    return (base_height_target - env.base_height).square()


def collision(env) -> torch.Tensor:
    """Number of thigh and calf shapes in contact (force above 0.1 N)."""
    return (env.sim.penalized_contact_force.norm(dim=-1) > 0.1).float().sum(dim=1)


def action_rate(env) -> torch.Tensor:
    """|a_t - a_{t-1}|^2 of ``env.charged_actions``: the applied or the mean actions (``env.rewards.action_terms_target``)."""
    h = env.charged_actions
    return (h.now - h.last).square().sum(dim=1)


def joint_power(env) -> torch.Tensor:
    """sum |tau| |qd| [W]."""
    return (env.sim.actuator.tau_applied.abs() * env.joint_vel.abs()).sum(dim=1)


def smoothness(env) -> torch.Tensor:
    """Second difference of ``env.charged_actions`` (as action_rate): |a_t - 2 a_{t-1} + a_{t-2}|^2."""
    h = env.charged_actions
    return (h.now - 2.0 * h.last + h.last_last).square().sum(dim=1)


def power_distribution(env) -> torch.Tensor:
    """Variance of the joint powers tau * qd across joints."""
    return (env.sim.actuator.tau_applied * env.joint_vel).var(dim=1)


def foot_clearance(env, foot_clearance_target: float) -> torch.Tensor:
    """sum_feet (p*_z - p_z)^2 |v_xy|: moving feet should swing at the target height."""
    speed = env.foot_vel[..., :2].norm(dim=-1)
    return ((foot_clearance_target - env.foot_height).square() * speed).sum(dim=1)


def feet_air_time(env, air_time_target: float) -> torch.Tensor:
    """sum_feet (t_swing - t*) at each touch-down, while a velocity is commanded (legged_gym, not in DreamWaQ's set).

    Rewards steps longer than ``air_time_target`` [s]: the push that gets a standing policy walking.
    """
    reward = ((env.foot_swing_time - air_time_target) * env.foot_touchdown).sum(dim=1)
    return reward * (env.commands[:, :2].norm(dim=1) > 0.1)


def dof_pos_limits(env, soft_dof_pos_limit: float) -> torch.Tensor:
    """Distance [rad] beyond the soft joint limits (a fraction of the model's range about its middle)."""
    lo, hi = env.soft_joint_limits(soft_dof_pos_limit)
    return ((lo - env.joint_pos).clamp(min=0.0) + (env.joint_pos - hi).clamp(min=0.0)).sum(dim=1)


def termination(env) -> torch.Tensor:
    """1 for an episode that ended by falling (not by time-out). The env adds it after clipping at zero."""
    return (env.terminated & ~env.time_out_buf).float()


def joint_tracking(env, joint_tracking_target: str) -> torch.Tensor:
    """HFPLP's (q_ref - q)^2: feed-forward torque, not a position error, should carry the load.

    With ``joint_tracking_target = "mean"`` q_ref is that of the policy's mean action
    (:meth:`~hfplp_newton.env.LocomotionEnv.step`'s ``action_mean``), so the term does not charge
    the exploration noise: E[(q_ref - q)^2] over the noise adds s_q^2 sigma^2 per joint. But it then
    depends on the sampled action only through q, and a sample whose q_ref lies nearer q earns nothing
    for it. ``"centered"`` charges (q_ref - q)^2 - (q_ref - q_ref_mean)^2 = (q_ref_mean - q)(2 q_ref -
    q_ref_mean - q): the "mean" charge on average over the noise, the sampled charge's signal per sample.
    """
    q_ref = env.sim.actuator.q_ref
    if joint_tracking_target == "sampled":
        return (q_ref - env.joint_pos).square().sum(dim=1)
    q_mean = env.sim.actuator.position_target(env.action_mean)
    if joint_tracking_target == "mean":
        return (q_mean - env.joint_pos).square().sum(dim=1)
    return ((q_mean - env.joint_pos) * (2.0 * q_ref - q_mean - env.joint_pos)).sum(dim=1)


REWARD_TERMS = {
    f.__name__: f
    for f in (
        tracking_lin_vel,
        tracking_ang_vel,
        lin_vel_z,
        ang_vel_xy,
        orientation,
        dof_acc,
        base_height,
        collision,
        action_rate,
        joint_power,
        smoothness,
        power_distribution,
        foot_clearance,
        feet_air_time,
        dof_pos_limits,
        joint_tracking,
        termination,
    )
}
