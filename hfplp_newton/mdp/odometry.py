"""Leg odometry: the base velocity each leg's kinematics give if its foot's contact point stands still, and its
average over the feet in contact, a velocity estimate a legged robot computes from its joint encoders, gyro and
foot contact sensors (the Go2's foot force sensors).

For leg k with contact point p_k (the foot sphere's lowest point), the leg's estimate in the base frame is
v_k = -(v_rel,k + omega x r_k) [m/s], where v_rel,k = sum_i qd_i a_i x (p_k - p_i) is the contact point's velocity
relative to the base from the leg's joint rates (axes a_i through anchors p_i) and r_k its position from the base
origin. With exact sensors it is the base origin's velocity less the slip of that point. The pose (anchors, axes,
points) comes from Newton's bodies, the rates from the joint state and the gyro as the sensors give them, so a
sensor's noise enters as it does on the robot. ``hfplp_newton.leg_kinematics`` computes the same estimate in the
deploy loop.
"""

from __future__ import annotations

import numpy as np
import torch

from ..leg_kinematics import CONTACT_FORCE_THRESHOLD, check_fade_in, fade_in
from ..math import quat_rotate, quat_rotate_inv

__all__ = ["CONTACT_FORCE_THRESHOLD", "LegOdometry", "stance_average"]


def stance_average(legs: torch.Tensor, contact: torch.Tensor) -> torch.Tensor:
    """Mean of the leg estimates ``legs`` (..., feet, 3) over the feet in ``contact`` (..., feet) [m/s]; over all
    feet where none is in contact (a flight phase: no leg knows better)."""
    weight = contact.to(legs.dtype)
    weight = torch.where(weight.sum(-1, keepdim=True) > 0, weight, torch.ones_like(weight)).unsqueeze(-1)
    return (legs * weight).sum(-2) / weight.sum(-2)


class LegOdometry:
    """The legs of one robot of a Newton model: for each foot, the joints from the base down to its body.

    Args:
        model: The Newton model (world 0's joints are read).
        layout: The env's ``RobotLayout`` (base body, foot bodies, joint order).
        foot_offset: Each foot sphere's centre in its body's frame (feet, 3) [m].
        foot_radius: Each foot sphere's radius (feet,) [m].
        contact_force: The vertical foot force [N] above which a foot counts as standing (``ObsCfg.odometry_contact_force``).
        frames: The policy frames :meth:`observe` averages the estimate over (``ObsCfg.odometry_frames``).
        fade_in_s: The seconds after a reset over which :meth:`observe` blends the planar estimate in from the
            velocity command (``ObsCfg.odometry_fade_in_s``; 0: none).
    """

    def __init__(self, model, layout, foot_offset: torch.Tensor, foot_radius: torch.Tensor,
                 contact_force: float = CONTACT_FORCE_THRESHOLD, frames: int = 1, fade_in_s: float = 0.0):
        if not contact_force > 0.0:
            raise ValueError(f"the odometry's foot contact force must be above 0 N, got {contact_force}")
        if int(frames) != frames or frames < 1:
            raise ValueError(f"env.observations.odometry_frames must be a whole number of frames >= 1, got {frames}")
        self.contact_force = float(contact_force)
        self.frames = int(frames)
        self.fade_in_s = check_fade_in(fade_in_s, "env.observations.odometry_fade_in_s")
        # the last estimates, how many of them count, and their slots' order; made at the first observe
        self._recent = self._count = self._slot = None
        parent, child = model.joint_parent.numpy(), model.joint_child.numpy()
        x_p, x_c, axis = model.joint_X_p.numpy(), model.joint_X_c.numpy(), model.joint_axis.numpy()
        qd_start = model.joint_qd_start.numpy()
        joint_of_child = {int(c): j for j, c in enumerate(child[: len(layout.joint_names) + 1])}
        bodies, anchors, axes, columns = [], [], [], []
        self.chains: list[dict] = []
        """Per foot, its leg as ``hfplp_newton.leg_kinematics`` reads it (``DeploySpec.legs``): the joints from the
        base down, with their frames and axes, and the foot sphere."""
        for k, foot in enumerate(layout.foot_bodies):
            chain, body = [], int(foot)
            while body != layout.base_body:
                if body not in joint_of_child:
                    raise ValueError(f"body {body} of a foot's leg has no joint to its parent")
                chain.append(joint_of_child[body])
                body = int(parent[chain[-1]])
            bodies.append([int(child[j]) for j in chain])
            anchors.append([x_c[j, :3] for j in chain])
            frame = [torch.as_tensor(x_c[j, 3:7], dtype=torch.float32) for j in chain]
            axes.append([quat_rotate(q, torch.as_tensor(axis[qd_start[j]], dtype=torch.float32)).numpy()
                         for q, j in zip(frame, chain)])
            columns.append([int(qd_start[j]) - layout.dof_offset for j in chain])
            top_down = chain[::-1]
            self.chains.append({
                "columns": columns[-1][::-1], "parent_frames": [x_p[j].tolist() for j in top_down],
                "child_frames": [x_c[j].tolist() for j in top_down], "axes": [axis[qd_start[j]].tolist() for j in top_down],
                "foot": str(model.shape_label[layout.foot_shapes[k]]).rsplit("/", 1)[-1],
                "foot_offset": foot_offset[k].tolist(), "foot_radius": float(foot_radius[k]),
            })
        if len({len(c) for c in bodies}) != 1:
            raise ValueError(f"the legs have different joint counts {[len(c) for c in bodies]}")
        device = foot_offset.device
        as_tensor = lambda x, dtype=torch.float32: torch.as_tensor(np.asarray(x), dtype=dtype, device=device)  # noqa: E731
        self.joint_bodies = as_tensor(bodies, torch.long)
        """(feet, joints) the child body of each leg joint."""
        self.joint_anchors = as_tensor(anchors)
        """(feet, joints, 3) each joint's anchor in its child body's frame [m]."""
        self.joint_axes = as_tensor(axes)
        """(feet, joints, 3) each joint's axis in its child body's frame."""
        self.joint_columns = as_tensor(columns, torch.long)
        """(feet, joints) each joint's column in the env's joint_vel."""
        self.base_body = layout.base_body
        self._down_radius = torch.nn.functional.pad(foot_radius.unsqueeze(-1), (2, 0))
        """(feet, 3) each foot sphere's centre less its lowest point [m]: (0, 0, r)."""

    def leg_velocities(self, body_q: torch.Tensor, foot_pos: torch.Tensor, joint_vel: torch.Tensor,
                       gyro: torch.Tensor) -> torch.Tensor:
        """Each leg's estimate of the base-origin velocity in the base frame (envs, feet, 3) [m/s]: the pose from the
        bodies' ``body_q`` (envs, bodies, 7: position, quaternion xyzw; world frame) and the foot spheres' centres
        ``foot_pos`` (envs, feet, 3; world frame, the env's ``foot_pos``), the rates from the joint rates
        ``joint_vel`` (envs, joints) [rad/s] and the gyro ``gyro`` (envs, 3) [rad/s, base frame], as sensors read
        them."""
        base_q = body_q[:, self.base_body]
        origin = base_q[:, :3]
        point = foot_pos - self._down_radius  # the spheres' lowest points
        joint_q = body_q[:, self.joint_bodies]  # (envs, feet, joints, 7)
        anchor = joint_q[..., :3] + quat_rotate(joint_q[..., 3:7], self.joint_anchors.expand_as(joint_q[..., :3]))
        axis = quat_rotate(joint_q[..., 3:7], self.joint_axes.expand_as(joint_q[..., :3]))
        lever = torch.cross(axis, point.unsqueeze(2) - anchor, dim=-1)  # (envs, feet, joints, 3) per unit rate
        v_rel = (joint_vel[:, self.joint_columns].unsqueeze(-1) * lever).sum(2)
        base_rot = base_q[:, 3:7].unsqueeze(1).expand(-1, point.shape[1], -1)
        r = quat_rotate_inv(base_rot, point - origin.unsqueeze(1))
        return -(quat_rotate_inv(base_rot, v_rel) + torch.cross(gyro.unsqueeze(1).expand_as(r), r, dim=-1))

    def policy_frame_estimate(self, env, noise: torch.Tensor) -> torch.Tensor:
        """The stance legs' estimate (envs, 3) [m/s] of ``env`` (a ``LocomotionEnv`` after its state refresh) as the
        sensors read it that gave the policy's newest frame: its joint rates and gyro with that frame's noise
        (``noise``: the noisy frame less the clean one, scaled as observed)."""
        columns = env.observation_groups.policy_columns(env)
        scales = env.cfg.observations.scales

        def sensed(term, value):
            at = columns.get(term)
            return value if at is None else value + noise[:, at] / scales.get(term, 1.0)

        legs = self.leg_velocities(env.sim.body_q, env.foot_pos, sensed("joint_vel", env.joint_vel),
                                   sensed("base_ang_vel", env.base_ang_vel))
        return stance_average(legs, env.sim.foot_contact_force[..., 2] > self.contact_force)

    def observe(self, env, noise: torch.Tensor, reset_mask: torch.Tensor) -> torch.Tensor:
        """The ``"odometry"`` observation (envs, 3) [m/s]: :meth:`policy_frame_estimate` averaged over the last
        ``frames`` calls (:meth:`averaged`), then faded in from the command after each reset (:func:`fade_in`)."""
        estimate = self.averaged(self.policy_frame_estimate(env, noise), reset_mask)
        if self.fade_in_s <= 0.0:
            return estimate
        return fade_in(estimate, env.commands[:, :2], env.episode_steps.to(estimate.dtype) * env.dt, self.fade_in_s)

    def averaged(self, estimate: torch.Tensor, reset_mask: torch.Tensor) -> torch.Tensor:
        """``estimate`` averaged over the last ``frames`` calls, one a policy frame; an env in ``reset_mask`` starts
        its average again. In place, so a recorded env step replays it (the buffers are made at the first call, which
        runs eagerly)."""
        if self.frames == 1:
            return estimate
        if self._recent is None:
            self._recent = estimate.new_zeros((self.frames, *estimate.shape))
            self._count = estimate.new_zeros(estimate.shape[0])
            self._slot = torch.arange(self.frames, device=estimate.device, dtype=estimate.dtype)
        self._recent[:-1].copy_(self._recent[1:].clone())
        self._recent[-1].copy_(estimate)
        self._count.copy_(torch.where(reset_mask, 1.0, (self._count + 1.0).clamp(max=float(self.frames))))
        counted = (self._slot.unsqueeze(1) >= self.frames - self._count.unsqueeze(0)).to(estimate.dtype)
        return (counted.unsqueeze(-1) * self._recent).sum(0) / self._count.unsqueeze(-1)
