"""Leg odometry (tools/experiments/leg_odometry.py): a foot at rest gives the base velocity, read from the frames."""

import os
import sys
from types import SimpleNamespace

import numpy as np
import pytest

sys.path.insert(0, os.path.join(os.path.dirname(__file__), "..", "tools", "experiments"))
import leg_odometry  # noqa: E402
from hfplp_newton.tools.sim2sim import DEFAULT_MJCF  # noqa: E402

JOINTS = [f"{leg}_{part}_joint" for leg in ("FL", "FR", "RL", "RR") for part in ("hip", "thigh", "calf")]
DEFAULT = [0.1, 0.8, -1.5, -0.1, 0.8, -1.5, 0.1, 1.0, -1.5, -0.1, 1.0, -1.5]
SPEC = SimpleNamespace(joint_names=JOINTS, default_joint_pos=DEFAULT, mode="position",
                       obs_terms=["base_ang_vel", "projected_gravity", "velocity_command", "joint_pos", "joint_vel", "last_action"],
                       obs_scales={"base_ang_vel": 0.25, "joint_pos": 1.0, "joint_vel": 0.05})


def _frame(omega, q, qd):
    return np.concatenate([0.25 * omega, [0, 0, -1], [1, 0, 0], q - np.asarray(DEFAULT), 0.05 * qd, np.zeros(12)])


def test_each_leg_gives_the_base_velocity_less_its_foots_world_velocity():
    import mujoco

    from hfplp_newton.sim2sim import MujocoRobot

    rng = np.random.default_rng(0)
    model = mujoco.MjModel.from_xml_path(DEFAULT_MJCF)
    data = mujoco.MjData(model)
    robot = MujocoRobot(model, JOINTS)
    for _ in range(3):
        v, omega = rng.normal(size=3), rng.normal(size=3)
        q, qd = np.asarray(DEFAULT) + 0.3 * rng.normal(size=12), 3.0 * rng.normal(size=12)
        robot.set_state(data, np.zeros(3), np.array([1.0, 0, 0, 0]), q, qd)
        data.qvel[robot.base_dadr : robot.base_dadr + 6] = np.concatenate([v, omega])  # identity pose: world = base
        mujoco.mj_forward(model, data)
        legs = leg_odometry.leg_velocities(_frame(omega, q, qd)[None], SPEC, DEFAULT_MJCF)[0]
        for k, foot in enumerate(leg_odometry.FEET):
            geom = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_GEOM, foot)
            world = np.zeros(6)
            mujoco.mj_objectVelocity(model, data, mujoco.mjtObj.mjOBJ_GEOM, geom, world, 0)
            np.testing.assert_allclose(legs[3 * k : 3 * k + 3], v - world[3:], atol=1e-4)  # = v for a foot at rest


def test_the_frame_layout_follows_the_terms_and_names_an_unknown_one():
    at = leg_odometry.frame_slices(SPEC)
    assert at["joint_pos"] == slice(9, 21) and at["joint_vel"] == slice(21, 33) and at["last_action"] == slice(33, 45)
    hybrid = SimpleNamespace(**{**vars(SPEC), "mode": "hybrid"})
    assert leg_odometry.frame_slices(hybrid)["last_action"] == slice(33, 57)
    with pytest.raises(ValueError, match="'height_scan'"):
        leg_odometry.frame_slices(SimpleNamespace(**{**vars(SPEC), "obs_terms": ["height_scan", "joint_pos"]}))
