"""Leg odometry of a deploy loop, in numpy: the base velocity the stance legs' kinematics give, from the joint
encoders, the gyro, the gravity direction and the foot contact sensors (``hfplp_newton.mdp.odometry`` computes the
same in training, where its derivation lies).

A leg is a chain of revolute joints from the base down to its foot, described as ``hfplp-export`` writes it into
``deploy.json`` (``DeploySpec.legs``): per joint its column in the joint vector, its frame in the parent body
(``parent_frames``: position [m], quaternion xyzw), its frame in the child body (``child_frames``) and its axis in
the joint frame; then the foot (``foot``: its geom's name), its sphere's centre in the last body's frame and its
radius [m]. A body's pose is its parent's pose times the parent frame, the joint's rotation and the inverse child
frame, as in Newton.
"""

from __future__ import annotations

import numpy as np

__all__ = ["CONTACT_FORCE_THRESHOLD", "check_fade_in", "fade_in", "leg_velocities", "stance_velocity"]

CONTACT_FORCE_THRESHOLD = 1.0
"""A foot is in contact when its vertical contact force exceeds this [N] (training's ``foot_contact``)."""


def _quat_mul(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    ax, ay, az, aw = a
    bx, by, bz, bw = b
    return np.array([aw * bx + ax * bw + ay * bz - az * by, aw * by - ax * bz + ay * bw + az * bx,
                     aw * bz + ax * by - ay * bx + az * bw, aw * bw - ax * bx - ay * by - az * bz])


def _rotate(q: np.ndarray, v: np.ndarray) -> np.ndarray:
    xyz, w = q[:3], q[3]
    t = 2.0 * np.cross(xyz, v)
    return v + w * t + np.cross(xyz, t)


def _compose(a: tuple, b: tuple) -> tuple:
    """Pose a * pose b, poses as (position, quaternion xyzw)."""
    return a[0] + _rotate(a[1], b[0]), _quat_mul(a[1], b[1])


def _inverse(a: tuple) -> tuple:
    conj = np.array([-a[1][0], -a[1][1], -a[1][2], a[1][3]])
    return -_rotate(conj, a[0]), conj


def _pose(frame) -> tuple:
    frame = np.asarray(frame, dtype=float)
    return frame[:3], frame[3:7]


def leg_velocities(legs: list[dict], q, qd, gyro, gravity) -> np.ndarray:
    """Each leg's estimate of the base velocity in the base frame (legs, 3) [m/s]: -(v_rel + omega x r) of its foot's
    contact point (the sphere's lowest point along ``gravity``, the unit gravity direction in the base frame), from
    the joint positions ``q`` [rad] and rates ``qd`` [rad/s] and the gyro ``gyro`` [rad/s, base frame]."""
    q, qd, gyro = (np.asarray(x, dtype=float) for x in (q, qd, gyro))
    down = np.asarray(gravity, dtype=float) / max(float(np.linalg.norm(gravity)), 1e-6)
    out = np.empty((len(legs), 3))
    for k, leg in enumerate(legs):
        pose = (np.zeros(3), np.array([0.0, 0.0, 0.0, 1.0]))
        anchors, axes = [], []
        for column, parent, child, axis in zip(leg["columns"], leg["parent_frames"], leg["child_frames"], leg["axes"]):
            joint = _compose(pose, _pose(parent))
            axis = np.asarray(axis, dtype=float)
            anchors.append(joint[0])
            axes.append(_rotate(joint[1], axis))
            half = 0.5 * q[column]
            turn = (np.zeros(3), np.concatenate([np.sin(half) * axis, [np.cos(half)]]))
            pose = _compose(_compose(joint, turn), _inverse(_pose(child)))
        point = pose[0] + _rotate(pose[1], np.asarray(leg["foot_offset"], dtype=float)) + leg["foot_radius"] * down
        v_rel = sum(qd[c] * np.cross(a, point - p) for c, a, p in zip(leg["columns"], axes, anchors))
        out[k] = -(v_rel + np.cross(gyro, point))
    return out


def stance_velocity(legs: list[dict], q, qd, gyro, gravity, contact) -> np.ndarray:
    """The base velocity estimate [m/s, base frame]: ``leg_velocities`` averaged over the feet in ``contact`` (one
    flag per leg), over every leg where none is."""
    per_leg = leg_velocities(legs, q, qd, gyro, gravity)
    weight = np.asarray(contact, dtype=float)
    if weight.sum() <= 0.0:
        weight = np.ones(len(legs))
    return (per_leg * weight[:, None]).sum(0) / weight.sum()


def check_fade_in(fade_in_s: float, setting: str) -> float:
    """``fade_in_s`` as a float; ``ValueError`` naming ``setting`` unless it is a finite number of seconds >= 0."""
    if not 0.0 <= fade_in_s < float("inf"):
        raise ValueError(f"{setting} must be a finite number of seconds >= 0, got {fade_in_s}")
    return float(fade_in_s)


def fade_in(estimate, command, elapsed_s, fade_in_s: float):
    """The planar (x, y) components of a base velocity ``estimate`` (..., 3) [m/s] blended in from the velocity
    ``command`` (..., 2) [m/s] over the first ``fade_in_s`` seconds after a reset, ``elapsed_s`` [s] into it
    (a float, or an array of one per row): c + s (v - c), s rising linearly from 0 to 1; the vertical component as
    it is. A speed loop written into a policy's weights (``reparam.add_speed_feedback``) acts on c + k (c - v): faded
    in, it asks for c itself at the start from standstill, where the stance odometry is three times noisier than in
    the walk (``docs/training.md``, 2026-12-25 08:55). A new array (numpy or torch, as ``estimate``)."""
    share = elapsed_s / fade_in_s
    share = share.clip(max=1.0)[..., None] if hasattr(share, "clip") else min(share, 1.0)
    out = estimate * 1.0
    out[..., :2] = command + share * (estimate[..., :2] - command)
    return out
