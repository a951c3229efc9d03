"""Sim-to-sim: a :class:`~hfplp_newton.deploy.DeployController` driving a robot in CPU MuJoCo.

The MuJoCo side of ``hfplp-sim2sim``: an MJCF (default: the Menagerie Go2 as shipped, with a ground
plane added), the robot's joints found by name, torques through its motors (or generalized forces
where a joint has none), and rollouts with the measurements a deploy check reports. Imports
MuJoCo, numpy and the project's config and terrain generator: neither Newton nor Warp (nor torch).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from .config import TerminationCfg
from .deploy import DeployController, gravity_in_base
from .leg_kinematics import CONTACT_FORCE_THRESHOLD

__all__ = ["FALL_HEIGHT", "MujocoRobot", "Rollout", "load_mjcf_with_ground", "rollout", "rough_patch"]

_RULE = TerminationCfg()
FALL_HEIGHT = _RULE.min_base_height
"""A base below this height [m] above the ground for ``FALL_SECONDS`` is a fall (the training rule)."""
FALL_SECONDS = _RULE.min_base_height_s
MAX_TILT = _RULE.max_tilt
"""A base tilted more than this [rad] is a fall."""


def rough_patch(amplitude: float = 0.05, size: float = 24.0, seed: int = 1):
    """A square of the training curriculum's random rough ground (``hfplp_newton.terrain``), centred on
    the origin; returns the ``TerrainMap`` (its ``origin`` moved so that the patch centre is at 0, 0)."""
    from .config import TerrainCfg
    from .terrain import generate_terrain

    cfg = TerrainCfg(kind="heightfield", num_rows=1, num_cols=1, size=size, border=0.0, proportions={"rough": 1.0},
                     rough_amplitude=[amplitude, amplitude], seed=seed)
    terrain = generate_terrain(cfg)
    half = (np.asarray(terrain.heights.shape) - 1) * terrain.cell_size / 2.0
    terrain.origin = (-float(half[0]), -float(half[1]))
    return terrain


def load_mjcf_with_ground(path: str, friction: float | None = None, terrain=None):
    """The MJCF at ``path`` with a ground added when it has none: a plane, or the heightfield of
    ``terrain`` (a ``TerrainMap``, e.g. :func:`rough_patch`); returns an ``MjModel``."""
    import mujoco

    spec = mujoco.MjSpec.from_file(path)
    has_plane = any(g.type == mujoco.mjtGeom.mjGEOM_PLANE for g in spec.worldbody.geoms)
    if terrain is not None:
        h = terrain.heights.astype(float)
        low, span = float(h.min()), max(float(h.max() - h.min()), 1e-3)
        nx, ny = h.shape
        field = spec.add_hfield(name="sim2sim_terrain", nrow=ny, ncol=nx,
                                size=[(nx - 1) * terrain.cell_size / 2, (ny - 1) * terrain.cell_size / 2, span, 0.1],
                                userdata=((h - low) / span).T.reshape(-1).tolist())  # MuJoCo: rows along y
        geom = spec.worldbody.add_geom()
        geom.name = "sim2sim_terrain"
        geom.type = mujoco.mjtGeom.mjGEOM_HFIELD
        geom.hfieldname = field.name
        geom.pos = [terrain.origin[0] + (nx - 1) * terrain.cell_size / 2, terrain.origin[1] + (ny - 1) * terrain.cell_size / 2, low]
        geom.rgba = [0.55, 0.6, 0.65, 1.0]
        has_plane = True  # the heightfield is the ground
    if not has_plane:
        checker = spec.add_texture(name="sim2sim_checker", type=mujoco.mjtTexture.mjTEXTURE_2D,
                                   builtin=mujoco.mjtBuiltin.mjBUILTIN_CHECKER, width=256, height=256,
                                   rgb1=[0.35, 0.4, 0.45], rgb2=[0.2, 0.25, 0.3])
        material = spec.add_material(name="sim2sim_ground", texrepeat=[8.0, 8.0])
        material.textures[mujoco.mjtTextureRole.mjTEXROLE_RGB] = checker.name
        ground = spec.worldbody.add_geom()
        ground.name = "sim2sim_ground"
        ground.type = mujoco.mjtGeom.mjGEOM_PLANE
        ground.size = [0.0, 0.0, 0.05]
        ground.material = material.name
        if friction is not None:
            ground.friction = [friction, 0.005, 0.0001]
        light = spec.worldbody.add_light()
        light.pos = [0.0, 0.0, 4.0]
        light.dir = [0.0, 0.0, -1.0]
    return spec.compile()


class MujocoRobot:
    """The floating-base robot of an ``MjModel``, with its joints in a deploy spec's order.

    Args:
        model: The ``MjModel``; its first free joint is the robot's base.
        joint_names: The policy's joints; each matches the one MuJoCo joint whose name ends with it.
        contact_threshold: The vertical foot force [N] above which :meth:`foot_contact` counts a foot as standing
            (the training env's is ``CONTACT_FORCE_THRESHOLD``).
    """

    def __init__(self, model, joint_names: list[str], contact_threshold: float = CONTACT_FORCE_THRESHOLD):
        import mujoco

        if not contact_threshold > 0.0:
            raise ValueError(f"the foot contact threshold must be a force above 0 N, got {contact_threshold}")
        self.model = model
        self.contact_threshold = float(contact_threshold)
        free = [j for j in range(model.njnt) if model.jnt_type[j] == mujoco.mjtJoint.mjJNT_FREE]
        if not free:
            raise ValueError("the MJCF has no free joint: the robot must have a floating base")
        self.base_joint = free[0]
        self.base_body = int(model.jnt_bodyid[self.base_joint])
        self.base_qadr = int(model.jnt_qposadr[self.base_joint])
        self.base_dadr = int(model.jnt_dofadr[self.base_joint])
        names = [mujoco.mj_id2name(model, mujoco.mjtObj.mjOBJ_JOINT, j) or "" for j in range(model.njnt)]
        joints = []
        for name in joint_names:
            hits = [j for j, n in enumerate(names) if n == name or n.endswith("_" + name) or n.endswith("/" + name)]
            if len(hits) != 1:
                raise ValueError(f"joint {name!r}: {len(hits)} MuJoCo joints match (the MJCF's joints: {', '.join(n for n in names if n)})")
            joints.append(hits[0])
        self.qadr = np.array([model.jnt_qposadr[j] for j in joints])
        self.dadr = np.array([model.jnt_dofadr[j] for j in joints])
        # a motor (gear 1, joint transmission) per joint drives it through ctrl; else qfrc_applied
        motor = {}
        for a in range(model.nu):
            if model.actuator_trntype[a] == mujoco.mjtTrn.mjTRN_JOINT and model.actuator_gainprm[a, 0] == 1.0 and model.actuator_biastype[a] == 0:
                motor[int(model.actuator_trnid[a, 0])] = a
        self.actuators = np.array([motor.get(j, -1) for j in joints])
        if model.nu and (self.actuators < 0).any():
            raise ValueError("the MJCF has actuators, but not a plain motor on every policy joint")
        self._foot_geoms: dict[tuple[str, ...], np.ndarray] = {}
        """The foot geoms of each foot-name list ``foot_contact`` was asked for."""

    def set_state(self, data, base_pos, base_quat_wxyz, q, qd=None) -> None:
        import mujoco

        data.qpos[self.base_qadr : self.base_qadr + 3] = base_pos
        data.qpos[self.base_qadr + 3 : self.base_qadr + 7] = base_quat_wxyz
        data.qpos[self.qadr] = q
        data.qvel[:] = 0.0
        if qd is not None:
            data.qvel[self.dadr] = qd
        mujoco.mj_forward(self.model, data)

    def imu(self, data) -> tuple[np.ndarray, np.ndarray]:
        """Base angular velocity in the base frame [rad/s] and gravity direction in the base frame."""
        quat = data.qpos[self.base_qadr + 3 : self.base_qadr + 7]
        return data.qvel[self.base_dadr + 3 : self.base_dadr + 6].copy(), gravity_in_base(quat)

    def joints(self, data) -> tuple[np.ndarray, np.ndarray]:
        return data.qpos[self.qadr].copy(), data.qvel[self.dadr].copy()

    def base_velocity(self, data) -> np.ndarray:
        """Base linear velocity in the base frame [m/s] (MuJoCo's free joint: world-frame linear velocity)."""
        import mujoco

        quat = data.qpos[self.base_qadr + 3 : self.base_qadr + 7]
        rot = np.zeros(9)
        mujoco.mju_quat2Mat(rot, quat)
        return rot.reshape(3, 3).T @ data.qvel[self.base_dadr : self.base_dadr + 3]

    def foot_contact(self, data, feet: list[str]) -> np.ndarray:
        """Per foot of ``feet`` (geom names: the MJCF's ``FL``, or Newton's compiled ``/go2/FL_calf/FL_1``), whether
        the vertical force of its contacts exceeds ``contact_threshold`` (a foot force sensor). Raises
        ValueError naming a foot no single geom matches."""
        import re

        import mujoco

        key = tuple(feet)
        if key not in self._foot_geoms:
            names = [mujoco.mj_id2name(self.model, mujoco.mjtObj.mjOBJ_GEOM, g) or "" for g in range(self.model.ngeom)]
            geoms = []
            for foot in feet:
                hits = [g for g, n in enumerate(names) if re.fullmatch(rf"(.*/)?{re.escape(foot)}(_\d+)?", n)]
                if len(hits) != 1:
                    raise ValueError(f"foot {foot!r}: {len(hits)} MuJoCo geoms match")
                geoms.append(hits[0])
            self._foot_geoms[key] = np.array(geoms)
        geoms = self._foot_geoms[key]
        load = np.zeros(len(geoms))
        force = np.zeros(6)
        for i in range(data.ncon):
            contact = data.contact[i]
            hit = np.flatnonzero((geoms == contact.geom1) | (geoms == contact.geom2))
            if hit.size:
                mujoco.mj_contactForce(self.model, data, i, force)
                load[hit[0]] += abs(contact.frame.reshape(3, 3).T[2] @ force[:3])  # world z of the contact force
        return load > self.contact_threshold

    def apply(self, data, tau: np.ndarray) -> None:
        if self.model.nu:
            data.ctrl[self.actuators] = tau
        else:
            data.qfrc_applied[self.dadr] = tau


@dataclass
class Rollout:
    """What a sim2sim rollout measured, per policy step."""

    time: np.ndarray
    base_pos: np.ndarray
    base_lin_vel: np.ndarray
    """Base frame [m/s]."""
    command: np.ndarray
    observations: np.ndarray
    """The policy's o_t at each step (after the step), scaled as in training."""
    torque_limit_share: float
    """Share of joint-substeps up to the fall whose torque was clamped at its motor limit (the env counts the
    same way: its episode ends at the fall)."""
    fell: bool
    fell_at: float
    odometry: np.ndarray | None = None
    """A policy on the stance odometry: the loop's estimate at each step (after the step), base frame [m/s]."""


def rollout(
    model,
    data,
    robot: MujocoRobot,
    controller: DeployController,
    seconds: float,
    command: Callable[[float], tuple[float, float, float]],
    on_step: Callable[[object, float], None] | None = None,
    ground_height: Callable[[float, float], float] | None = None,
) -> Rollout:
    """Run ``controller`` from ``data``'s state for ``seconds``: observe, act, then ``decimation`` physics
    substeps with the hybrid law evaluated at each, as the training env steps. ``ground_height(x, y)``
    [m] is the terrain under the base for the fall rule (default: flat ground at 0)."""
    import mujoco

    spec = controller.spec
    model.opt.timestep = spec.physics_dt
    controller.reset()
    steps = int(round(seconds / spec.policy_dt))
    t_log, pos, vel, cmd_log, obs_log, odometry = [], [], [], [], [], []
    at_limit, total = 0, 0
    low_steps, fell_at = 0, float("nan")
    limit_steps = max(1, int(np.ceil(FALL_SECONDS / spec.policy_dt - 1e-6)))

    feet = [leg["foot"] for leg in spec.legs]

    def observe(t: float) -> np.ndarray:
        ang, grav = robot.imu(data)
        q, qd = robot.joints(data)
        contact = robot.foot_contact(data, feet) if controller.reads_odometry else None
        return controller.observe(ang, grav, command(t), q, qd, contact)

    observe(0.0)
    for k in range(steps):
        t = k * spec.policy_dt
        if on_step is not None:
            on_step(data, t)
        controller.act()
        for _ in range(spec.decimation):
            q, qd = robot.joints(data)
            tau = controller.torque(q, qd)
            if np.isnan(fell_at):  # as in the env, whose episode ends at the fall: not the robot on the ground
                at_limit += int((np.abs(tau) >= controller.tau_max).sum())
                total += tau.size
            robot.apply(data, tau)
            mujoco.mj_step(model, data)
        observe(t + spec.policy_dt)
        base = data.qpos[robot.base_qadr : robot.base_qadr + 3].copy()
        _, grav = robot.imu(data)
        ground = 0.0 if ground_height is None else float(ground_height(base[0], base[1]))
        low_steps = low_steps + 1 if base[2] - ground < FALL_HEIGHT else 0
        if np.isnan(fell_at) and (low_steps >= limit_steps or grav[2] > -np.cos(MAX_TILT) or not np.isfinite(base).all()):
            fell_at = t + spec.policy_dt
        t_log.append(t + spec.policy_dt)
        pos.append(base)
        vel.append(robot.base_velocity(data))
        cmd_log.append(np.asarray(command(t), dtype=float))
        obs_log.append(controller.history[-1].copy())
        if controller.reads_odometry:
            odometry.append(controller.velocity.copy())
    return Rollout(
        time=np.asarray(t_log),
        base_pos=np.asarray(pos),
        base_lin_vel=np.asarray(vel),
        command=np.asarray(cmd_log),
        observations=np.asarray(obs_log),
        torque_limit_share=at_limit / max(total, 1),
        fell=not np.isnan(fell_at),
        fell_at=fell_at,
        odometry=np.asarray(odometry) if controller.reads_odometry else None,
    )
