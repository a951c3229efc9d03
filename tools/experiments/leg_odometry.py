"""Leg odometry from a policy's observation frames: for each leg, the base velocity that leg's kinematics give if its
foot stands still, v_leg = -(J_leg(q) qd + omega x p_foot(q)) in the base frame [m/s], from the frame's joint
positions, joint velocities and gyro (unscaled by the run's observation scales) and the Go2's leg kinematics in
MuJoCo. The stance legs' values are the base velocity; the swing legs' are not, and which is which is left to the
estimator fitted on them (``estimator_capacity.py --frames noisy_odometry``). The robot senses all of it: a
deployable input.
"""

from __future__ import annotations

import numpy as np

__all__ = ["FEET", "add_leg_odometry", "frame_slices", "leg_velocities"]

FEET = ("FL", "FR", "RL", "RR")
"""The Go2's foot geoms, one per leg."""


def frame_slices(spec) -> dict[str, slice]:
    """Where each observation term lies in one frame of ``spec`` (a DeploySpec): term -> slice.

    Raises ValueError naming a term whose width is not known."""
    joints = len(spec.joint_names)
    widths = {"base_lin_vel": 3, "base_ang_vel": 3, "projected_gravity": 3, "velocity_command": 3, "joint_pos": joints,
              "joint_vel": joints, "joint_torque": joints,
              "last_action": 2 * joints if spec.mode == "hybrid" else joints}
    out, start = {}, 0
    for term in spec.obs_terms:
        if term not in widths:
            raise ValueError(f"observation term {term!r}: its width in a frame is not known here")
        out[term] = slice(start, start + widths[term])
        start += widths[term]
    return out


def leg_velocities(frames: np.ndarray, spec, mjcf: str) -> np.ndarray:
    """Per frame (..., frame) of ``spec``'s layout, each leg's odometry velocity (..., 12), legs in ``FEET`` order,
    computed on the robot of ``mjcf`` with its base fixed at the origin (world frame = base frame)."""
    import mujoco

    from hfplp_newton.sim2sim import MujocoRobot

    at = frame_slices(spec)
    flat = frames.reshape(-1, frames.shape[-1]).astype(np.float64)
    scales = spec.obs_scales
    omega = flat[:, at["base_ang_vel"]] / scales.get("base_ang_vel", 1.0)
    q = flat[:, at["joint_pos"]] / scales.get("joint_pos", 1.0) + np.asarray(spec.default_joint_pos)
    qd = flat[:, at["joint_vel"]] / scales.get("joint_vel", 1.0)
    model = mujoco.MjModel.from_xml_path(mjcf)
    data = mujoco.MjData(model)
    robot = MujocoRobot(model, spec.joint_names)
    feet = [mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_GEOM, f) for f in FEET]
    if min(feet) < 0:
        raise ValueError(f"{mjcf}: no foot geom among {FEET}")
    out = np.empty((flat.shape[0], 3 * len(FEET)))
    velocity = np.zeros(6)
    for i in range(flat.shape[0]):
        robot.set_state(data, np.zeros(3), np.array([1.0, 0.0, 0.0, 0.0]), q[i], qd[i])
        for k, geom in enumerate(feet):
            mujoco.mj_objectVelocity(model, data, mujoco.mjtObj.mjOBJ_GEOM, geom, velocity, 0)  # [angular, linear], world
            out[i, 3 * k : 3 * k + 3] = -(velocity[3:] + np.cross(omega[i], data.geom_xpos[geom]))
    return out.reshape(*frames.shape[:-1], 3 * len(FEET)).astype(np.float32)


def add_leg_odometry(run: str, rollouts: list[dict], kinds: set[str], mjcf: str | None = None) -> None:
    """Give each rollout (``estimator_capacity.collect``'s dict) a frame kind ``<kind>_odometry`` per kind of
    ``kinds`` (``noisy``, ``clean``): the frame with its 12 leg-odometry velocities appended. ``mjcf``: the robot's
    kinematics (default: the shipped Go2, the training robot's legs)."""
    import tempfile

    from hfplp_newton.deploy import DeploySpec
    from hfplp_newton.tools.export import export
    from hfplp_newton.tools.sim2sim import DEFAULT_MJCF

    with tempfile.TemporaryDirectory() as tmp:
        export(run, tmp, [])  # only deploy.json: the run's observation layout and default pose
        spec = DeploySpec.load(f"{tmp}/deploy.json")
    for rollout in rollouts:
        for kind in kinds:
            frames = rollout[kind]
            rollout[f"{kind}_odometry"] = np.concatenate([frames, leg_velocities(frames, spec, mjcf or DEFAULT_MJCF)], -1)
