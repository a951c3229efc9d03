"""Leg odometry from a policy's observation frames: for each leg, the base velocity that leg's kinematics give if its
foot stands still, v_leg = -(J_leg(q) qd + omega x p_foot(q)) in the base frame [m/s], from the frame's joint
positions, joint velocities and gyro (unscaled by the run's observation scales) and the Go2's leg kinematics in
MuJoCo. The stance legs' values are the base velocity; the swing legs' are not, and which is which is left to the
estimator fitted on them (``estimator_capacity.py --frames noisy_odometry``). The robot senses all of it: a
deployable input.
"""

from __future__ import annotations

import numpy as np

__all__ = ["FEET", "LegKinematics", "add_leg_odometry", "frame_slices", "leg_velocities", "run_spec"]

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


class LegKinematics:
    """The Go2's legs of ``mjcf`` with the base fixed at the origin (world frame = base frame), read through frames of
    ``spec``'s layout (a DeploySpec). Raises ValueError if ``mjcf`` has no foot geom of ``FEET``."""

    def __init__(self, spec, mjcf: str):
        import mujoco

        from hfplp_newton.sim2sim import MujocoRobot

        self.spec, self.at = spec, frame_slices(spec)
        self.model = mujoco.MjModel.from_xml_path(mjcf)
        self.data = mujoco.MjData(self.model)
        self.robot = MujocoRobot(self.model, spec.joint_names)
        self.feet = [mujoco.mj_name2id(self.model, mujoco.mjtObj.mjOBJ_GEOM, f) for f in FEET]
        if min(self.feet) < 0:
            raise ValueError(f"{mjcf}: no foot geom among {FEET}")

    def velocities(self, frames: np.ndarray, contact_point: bool = False) -> np.ndarray:
        """Per frame (..., frame), each leg's odometry velocity (..., 12) [m/s], legs in ``FEET`` order. The point
        that stands still is the foot sphere's centre, or with ``contact_point`` its lowest point along the frame's
        gravity direction (a rolling foot's centre moves at omega_calf x r while its contact point stands)."""
        import mujoco

        at, scales, model, data = self.at, self.spec.obs_scales, self.model, self.data
        flat = frames.reshape(-1, frames.shape[-1]).astype(np.float64)
        omega = flat[:, at["base_ang_vel"]] / scales.get("base_ang_vel", 1.0)
        q = flat[:, at["joint_pos"]] / scales.get("joint_pos", 1.0) + np.asarray(self.spec.default_joint_pos)
        qd = flat[:, at["joint_vel"]] / scales.get("joint_vel", 1.0)
        down = flat[:, at["projected_gravity"]] / scales.get("projected_gravity", 1.0)
        down = down / np.maximum(np.linalg.norm(down, axis=-1, keepdims=True), 1e-6)
        radius = model.geom_size[self.feet, 0] if contact_point else np.zeros(len(self.feet))
        out = np.empty((flat.shape[0], 3 * len(FEET)))
        velocity = np.zeros(6)
        for i in range(flat.shape[0]):
            self.robot.set_state(data, np.zeros(3), np.array([1.0, 0.0, 0.0, 0.0]), q[i], qd[i])
            for k, geom in enumerate(self.feet):
                mujoco.mj_objectVelocity(model, data, mujoco.mjtObj.mjOBJ_GEOM, geom, velocity, 0)  # [angular, linear]
                lever = radius[k] * down[i]  # centre -> contact point
                point = data.geom_xpos[geom] + lever
                out[i, 3 * k : 3 * k + 3] = -(velocity[3:] + np.cross(velocity[:3], lever) + np.cross(omega[i], point))
        return out.reshape(*frames.shape[:-1], 3 * len(FEET)).astype(np.float32)


def leg_velocities(frames: np.ndarray, spec, mjcf: str, contact_point: bool = False) -> np.ndarray:
    """``LegKinematics(spec, mjcf).velocities(frames, contact_point)``: each leg's odometry velocity per frame."""
    return LegKinematics(spec, mjcf).velocities(frames, contact_point)


def run_spec(run: str):
    """The DeploySpec ``hfplp-export`` writes for ``run``: its observation layout, scales and default pose."""
    import tempfile

    from hfplp_newton.deploy import DeploySpec
    from hfplp_newton.tools.export import export

    with tempfile.TemporaryDirectory() as tmp:
        export(run, tmp, [])  # only deploy.json
        return DeploySpec.load(f"{tmp}/deploy.json")


def add_leg_odometry(run: str, rollouts: list[dict], kinds: set[str], mjcf: str | None = None) -> None:
    """Give each rollout (``estimator_capacity.collect``'s dict) a frame kind ``<kind>_odometry`` per kind of
    ``kinds`` (``noisy``, ``clean``): the frame with its 12 leg-odometry velocities appended. ``mjcf``: the robot's
    kinematics (default: the shipped Go2, the training robot's legs)."""
    from hfplp_newton.tools.sim2sim import DEFAULT_MJCF

    spec = run_spec(run)
    for rollout in rollouts:
        for kind in kinds:
            frames = rollout[kind]
            rollout[f"{kind}_odometry"] = np.concatenate([frames, leg_velocities(frames, spec, mjcf or DEFAULT_MJCF)], -1)
