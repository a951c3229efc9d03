"""The deploy loop of a trained policy: observation history, policy call and hybrid actuator law.

Everything here is numpy (and the exported policy): no Newton, no Warp, no torch training code, so
it can be carried to a robot or to another simulator (``hfplp-sim2sim``). One policy step:

1. :meth:`DeployController.observe` builds o_t from the IMU (base angular velocity, gravity in the
   base frame), the command, the joint state, the torque applied in the last substep and the last
   action, scaled and clipped as in training, and pushes it into the H-step history; a policy that reads
   the stance legs' odometry (``extra_inputs`` ``["stance_odometry"]``) also gets the foot contacts, and the
   velocity estimate of ``hfplp_newton.leg_kinematics``;
2. :meth:`DeployController.act` runs the policy on the history (and that estimate) and maps the action to
   q_ref = q_default + s_q a_q and tau_ff = tau_offset + s_tau a_tau (Eq. 5);
3. :meth:`DeployController.torque`, every physics substep (or motor-control tick), evaluates Eq. 6,
   tau = clamp(tau_ff + Kp (q_ref - q) - Kd qd, -tau_max, tau_max).

:class:`DeploySpec` holds every number the loop needs; ``hfplp-export`` writes it as ``deploy.json``
beside the exported policy.
"""

from __future__ import annotations

import json
import os
from collections.abc import Callable
from dataclasses import asdict, dataclass, field

import numpy as np

from .leg_kinematics import CONTACT_FORCE_THRESHOLD, check_fade_in, fade_in, stance_velocity

__all__ = ["DEPLOY_OBS_TERMS", "ODOMETRY_ACTOR_GROUPS", "ODOMETRY_INPUT", "DeployController", "DeploySpec", "gravity_in_base", "load_exported_policy",
           "reads_stance_odometry", "reexpress_targets", "spec_from_config"]

DEPLOY_OBS_TERMS = ("base_ang_vel", "projected_gravity", "velocity_command", "joint_pos", "joint_vel", "joint_torque", "last_action")
"""The proprioceptive terms a deploy loop can measure, in any order a policy was trained with."""


@dataclass
class DeploySpec:
    """What a deploy loop needs to know of a trained policy (SI units)."""

    joint_names: list[str]
    default_joint_pos: list[float]
    """[rad], in ``joint_names`` order (the policy's action and observation order)."""
    torque_limits: list[float]
    """[N·m] per joint."""
    mode: str
    """"hybrid" (actions q_ref and tau_ff, 24 for the Go2) or "position" (q_ref, 12)."""
    kp: float
    kd: float
    position_scale: float
    torque_scale: float
    tau_offset: list[float]
    """tau_ff's zero per joint [N·m] (the stance torques, or zeros)."""
    clip_actions: float
    obs_terms: list[str]
    obs_scales: dict[str, float]
    obs_clip: float
    history_length: int
    policy_dt: float
    """Seconds between policy steps."""
    physics_dt: float
    """Seconds between torque updates (the training substep)."""
    extra_inputs: list[str] = field(default_factory=list)
    """Inputs beyond the history: ["base_action"] for a DAAC policy (its base is exported beside it,
    in ``base/``); empty for stage-1 policies."""
    compensation_scale: float = 0.0
    """DAAC: delta_tau = compensation_scale * clip(a, +-compensation_clip) [N·m] (Eq. 9)."""
    compensation_clip: float = 0.0
    legs: list[dict] = field(default_factory=list)
    """Each foot's leg (``hfplp_newton.leg_kinematics``), for a policy whose extra input is ``stance_odometry``."""
    odometry_contact_force: float = CONTACT_FORCE_THRESHOLD
    """[N] the vertical foot force above which the stance odometry counts a foot as standing (training's
    ``env.observations.odometry_contact_force``)."""
    odometry_fade_in_s: float = 0.0
    """[s] from the loop's start (a reset), the stance odometry's v_x and v_y blend in from the command
    (training's ``env.observations.odometry_fade_in_s``; ``leg_kinematics.fade_in``)."""
    pd_fraction: float = 1.0
    """alpha of the actuator law the policy was trained with (``env.actuator.pd_fraction``): the motors get alpha of
    its PD error, the rest in tau_ff (:func:`reexpress_targets`)."""

    def save(self, path: str) -> str:
        from .io import atomic_write_text

        atomic_write_text(path, json.dumps(asdict(self), indent=1))
        return path

    @classmethod
    def load(cls, path: str) -> DeploySpec:
        with open(path) as f:
            data = json.load(f)
        spec = cls(**data)
        unknown = [t for t in spec.obs_terms if t not in DEPLOY_OBS_TERMS]
        if unknown:
            raise ValueError(f"{path}: observation terms {unknown} cannot be measured by a deploy loop")
        return spec

    @property
    def num_joints(self) -> int:
        return len(self.joint_names)

    @property
    def decimation(self) -> int:
        return int(round(self.policy_dt / self.physics_dt))


ODOMETRY_INPUT = "stance_odometry"
"""The extra input of a policy that reads the stance legs' odometry (:func:`reads_stance_odometry`): the base velocity estimate
of the stance legs [m/s, base frame], after the history."""


ODOMETRY_ACTOR_GROUPS = ["policy", "odometry"]
"""``train.obs_groups.actor`` of an MLP actor (HFPLP's) that reads the stance legs' odometry (3, m/s, base frame) after
the history: the input order of its export."""


def reads_stance_odometry(cfg) -> bool:
    """Whether the actor of a task config (``TaskCfg``) reads the stance legs' odometry after the history: DreamWaQ's
    with ``train.actor.velocity_input = "odometry"``, or an MLP actor (HFPLP's) whose ``train.obs_groups.actor`` is
    ``["policy", "odometry"]``. Raises ValueError where the actor reads the odometry in another order (its export would
    take another input than the deploy loop gives)."""
    groups = list(cfg.train.obs_groups.get("actor", []))
    by_groups = groups == ODOMETRY_ACTOR_GROUPS
    if "odometry" in groups and not by_groups:
        raise ValueError(f"train.obs_groups.actor = {groups}: a policy reads the stance odometry as {ODOMETRY_ACTOR_GROUPS} "
                         "(the history, then the velocity)")
    by_estimate = cfg.train.actor.get("velocity_input") == "odometry"
    if by_groups and by_estimate:
        raise ValueError("train.actor.velocity_input = 'odometry' and train.obs_groups.actor ['policy', 'odometry'] read "
                         "the odometry twice: DreamWaQ's actor takes it as its velocity input, an MLP actor as a group")
    return by_groups or by_estimate


def spec_from_config(cfg, joint_names: list[str], default_joint_pos, torque_limits, tau_offset,
                     legs: list[dict] | None = None) -> DeploySpec:
    """The :class:`DeploySpec` of a task config (``TaskCfg``) and its robot's joints; ``legs``: the robot's legs
    (``LegOdometry.chains``), which a policy that reads the stance odometry needs.

    Raises ValueError if such a policy gets no ``legs``, or reads the odometry averaged over frames (the loop
    computes one frame's)."""
    a, o, s = cfg.env.actuator, cfg.env.observations, cfg.env.sim
    odometry = reads_stance_odometry(cfg)
    if odometry and not legs:
        raise ValueError("the policy reads the stance legs' odometry: the deploy spec needs the robot's legs")
    if odometry and o.odometry_frames != 1:
        raise ValueError(f"env.observations.odometry_frames = {o.odometry_frames}: the deploy loop computes the stance "
                         "odometry of one frame; export this policy with odometry_frames = 1")
    extra = ["base_action"] if cfg.daac.base_checkpoint else [ODOMETRY_INPUT] if odometry else []
    return DeploySpec(
        joint_names=list(joint_names),
        default_joint_pos=[float(x) for x in default_joint_pos],
        torque_limits=[float(x) for x in torque_limits],
        mode=a.mode,
        kp=float(a.kp),
        kd=float(a.kd),
        position_scale=float(a.position_scale),
        torque_scale=float(a.torque_scale),
        tau_offset=[float(x) for x in tau_offset],
        clip_actions=float(a.clip_actions),
        obs_terms=list(o.policy),
        obs_scales={t: float(o.scales.get(t, 1.0)) for t in o.policy},
        obs_clip=float(o.clip),
        history_length=int(o.history_length),
        policy_dt=float(s.dt * s.decimation),
        physics_dt=float(s.dt),
        extra_inputs=extra,
        compensation_scale=float(cfg.daac.torque_scale) if cfg.daac.base_checkpoint else 0.0,
        compensation_clip=DAAC_CLIP_ACTIONS if cfg.daac.base_checkpoint else 0.0,
        legs=list(legs) if odometry else [],
        odometry_contact_force=float(o.odometry_contact_force),
        odometry_fade_in_s=float(o.odometry_fade_in_s) if odometry else 0.0,
        pd_fraction=float(a.pd_fraction),
    )


DAAC_CLIP_ACTIONS = 10.0
"""Bound on DAAC's raw action (``CompensationEnv``'s default)."""


def reexpress_targets(q_ref, tau_ff, q, alpha: float, kp0):
    """(q_ref', tau_ff') = (q + alpha e, tau_ff + kp0 (1 - alpha) e) with e = q_ref - q: the same ``kp0 q_ref +
    tau_ff``, so at gain ``kp0`` the hybrid law's torque is unchanged at every q, with alpha of the PD error left
    [rad, N·m]. Plain arithmetic: numpy arrays (the deploy loop) or torch tensors (the env) alike."""
    err = q_ref - q
    return q + alpha * err, tau_ff + kp0 * (1.0 - alpha) * err


def gravity_in_base(quat_wxyz: np.ndarray) -> np.ndarray:
    """The unit gravity direction (0, 0, -1) in the frame of a body with orientation ``quat_wxyz``."""
    w, x, y, z = np.asarray(quat_wxyz, dtype=float) / np.linalg.norm(quat_wxyz)
    # third row of R (world <- body), negated: R^T (0, 0, -1)
    return -np.array([2.0 * (x * z - w * y), 2.0 * (y * z + w * x), 1.0 - 2.0 * (x * x + y * y)])


class DeployController:
    """Observation history, policy and hybrid actuator law of one robot.

    Args:
        spec: The (stage-1) policy's :class:`DeploySpec`.
        policy: ``(1, inputs) float32 array -> (1, actions) array``: the exported policy
            (:func:`load_exported_policy`).
        compensation: For a DAAC deployment, its spec and exported policy: it acts on the same
            history followed by the base action, and its delta_tau joins the torque (Eq. 9).
        pd_fraction: alpha in (0, 1], the share of the policy's PD error e = q_ref - q (q at the observation) that
            the motors' PD sees: q_ref' = q + alpha e, and tau_ff' = tau_ff + Kp0 (1 - alpha) e with Kp0 the trained
            gain (``spec.kp`` at construction). At Kp0 every substep's torque is the policy's own; where the motors'
            gain differs from Kp0 (a gain error, the paper's Fig. 7) the torque moves by alpha of what it would.
            1: the policy's targets as they are. A position policy gets a feed-forward torque this way too. It
            composes with the spec's own ``pd_fraction`` (a policy trained with a split): the motors get
            ``spec.pd_fraction * pd_fraction`` of the PD error.
    """

    def __init__(self, spec: DeploySpec, policy: Callable[[np.ndarray], np.ndarray],
                 compensation: tuple[DeploySpec, Callable[[np.ndarray], np.ndarray]] | None = None,
                 pd_fraction: float = 1.0):
        if spec.mode not in ("hybrid", "position"):
            raise ValueError(f"deploy spec: mode must be 'hybrid' or 'position', got {spec.mode!r}")
        if not 0.0 < pd_fraction <= 1.0:
            raise ValueError(f"deploy loop: pd_fraction must be in (0, 1], got {pd_fraction}")
        if not 0.0 < spec.pd_fraction <= 1.0:
            raise ValueError(f"deploy spec: pd_fraction must be in (0, 1], got {spec.pd_fraction}")
        check_fade_in(spec.odometry_fade_in_s, "deploy spec: odometry_fade_in_s")
        self.pd_fraction = float(pd_fraction) * float(spec.pd_fraction)
        self.kp_assumed = float(spec.kp)
        """The gain the policy's targets assume (the trained Kp) [N·m/rad]; the re-expression of ``pd_fraction``
        keeps the torque at it, also when ``spec`` is later replaced by one of another Kp (a gain mismatch)."""
        self.spec = spec
        if self.reads_odometry:
            if not spec.legs:
                raise ValueError(f"deploy spec: the policy reads {ODOMETRY_INPUT!r} but the spec holds no legs")
        elif spec.extra_inputs:
            raise ValueError(f"deploy loop: the policy takes {spec.extra_inputs} too (a DAAC policy): give it as "
                             "compensation= on its base policy's controller")
        if compensation is not None:
            daac = compensation[0]
            if daac.extra_inputs != ["base_action"] or daac.compensation_scale <= 0.0:
                raise ValueError(f"compensation: not a DAAC policy (extra inputs {daac.extra_inputs}, scale {daac.compensation_scale})")
            if (daac.obs_terms, daac.history_length, daac.joint_names) != (spec.obs_terms, spec.history_length, spec.joint_names):
                raise ValueError("compensation: the DAAC policy was trained on another observation layout than its base")
        self.compensation = compensation
        self.policy = policy
        n = spec.num_joints
        self.default_joint_pos = np.asarray(spec.default_joint_pos, dtype=float)
        self.tau_max = np.asarray(spec.torque_limits, dtype=float)
        self.tau_offset = np.asarray(spec.tau_offset, dtype=float)
        self.num_actions = 2 * n if spec.mode == "hybrid" else n
        self.reset()

    def reset(self) -> None:
        """Forget the history; the next observation fills it (a fresh episode has no past)."""
        n = self.spec.num_joints
        self.last_action = np.zeros(self.num_actions)
        self.last_torque = np.zeros(n)
        self.q_ref = self.default_joint_pos.copy()
        self.tau_ff = self.tau_offset.copy() if self.spec.mode == "hybrid" else np.zeros(n)
        self.delta_tau = np.zeros(n)
        self.q_observed = self.default_joint_pos.copy()
        """The joint positions of the last observation [rad]: the q of ``pd_fraction``'s re-expression."""
        self.history: np.ndarray | None = None
        self.velocity = np.zeros(3)
        """The stance odometry of the last observation [m/s] (a policy that reads it)."""
        self.observations = 0
        """Observations since the reset: the time of the odometry's fade-in."""

    @property
    def reads_odometry(self) -> bool:
        """Whether the policy reads the stance legs' odometry (``observe`` then needs the foot contacts)."""
        return self.spec.extra_inputs == [ODOMETRY_INPUT]

    def observation(self, ang_vel_b, gravity_b, command, q, qd) -> np.ndarray:
        """o_t, scaled and clipped as in training (uses the last action and the last substep's torque)."""
        values = {
            "base_ang_vel": np.asarray(ang_vel_b, dtype=float),
            "projected_gravity": np.asarray(gravity_b, dtype=float),
            "velocity_command": np.asarray(command, dtype=float),
            "joint_pos": np.asarray(q, dtype=float) - self.default_joint_pos,
            "joint_vel": np.asarray(qd, dtype=float),
            "joint_torque": self.last_torque,
            "last_action": self.last_action,
        }
        parts = [values[t] * self.spec.obs_scales.get(t, 1.0) for t in self.spec.obs_terms]
        return np.clip(np.concatenate(parts), -self.spec.obs_clip, self.spec.obs_clip)

    def observe(self, ang_vel_b, gravity_b, command, q, qd, foot_contact=None) -> np.ndarray:
        """Push o_t into the history; returns the flat history (oldest first), the policy's input. ``foot_contact``:
        one flag per leg of ``spec.legs`` (a foot force above its threshold), for a policy that reads the stance
        odometry; raises ValueError if such a policy gets none."""
        if self.reads_odometry:
            if foot_contact is None or len(foot_contact) != len(self.spec.legs):
                raise ValueError(f"deploy loop: the policy reads the stance odometry: observe needs "
                                 f"{len(self.spec.legs)} foot contact flags, got {foot_contact!r}")
            self.velocity = stance_velocity(self.spec.legs, q, qd, ang_vel_b, gravity_b, foot_contact)
            if self.spec.odometry_fade_in_s > 0.0:
                self.velocity = fade_in(self.velocity, np.asarray(command, dtype=float)[:2],
                                        self.observations * self.spec.policy_dt, self.spec.odometry_fade_in_s)
        self.observations += 1
        obs = self.observation(ang_vel_b, gravity_b, command, q, qd)
        self.q_observed = np.array(q, dtype=float)
        if self.history is None:
            self.history = np.tile(obs, (self.spec.history_length, 1))
        else:
            self.history = np.concatenate([self.history[1:], obs[None]], axis=0)
        return self.history.reshape(-1)

    def act(self) -> np.ndarray:
        """Run the policy on the history and set the targets; returns the (clipped) action."""
        if self.history is None:
            raise RuntimeError("DeployController.act before observe: there is no observation yet")
        x = self.history.reshape(-1)
        if self.reads_odometry:
            x = np.concatenate([x, self.velocity])
        out = np.asarray(self.policy(x[None].astype(np.float32)), dtype=float).reshape(-1)
        a = np.clip(out, -self.spec.clip_actions, self.spec.clip_actions)
        n = self.spec.num_joints
        self.q_ref = self.default_joint_pos + self.spec.position_scale * a[:n]
        if self.spec.mode == "hybrid":
            self.tau_ff = self.tau_offset + self.spec.torque_scale * a[n : 2 * n]
        else:
            self.tau_ff = np.zeros(n)
        if self.pd_fraction < 1.0:
            self.q_ref, self.tau_ff = reexpress_targets(self.q_ref, self.tau_ff, self.q_observed, self.pd_fraction,
                                                        self.kp_assumed)
        self.last_action = a
        if self.compensation is not None:
            daac, daac_policy = self.compensation
            x = np.concatenate([self.history.reshape(-1), a])[None].astype(np.float32)
            d = np.clip(np.asarray(daac_policy(x), dtype=float).reshape(-1), -daac.compensation_clip, daac.compensation_clip)
            self.delta_tau = daac.compensation_scale * d
        return a

    def torque(self, q, qd) -> np.ndarray:
        """Eq. 6 (plus DAAC's delta_tau, Eq. 9) for one substep, clamped to the motor limits [N·m];
        remembered for the next observation."""
        tau = self.tau_ff + self.spec.kp * (self.q_ref - np.asarray(q, dtype=float)) - self.spec.kd * np.asarray(qd, dtype=float)
        self.last_torque = np.clip(tau + self.delta_tau, -self.tau_max, self.tau_max)
        return self.last_torque


def load_exported_policy(path: str) -> Callable[[np.ndarray], np.ndarray]:
    """The policy of ``hfplp-export``: ``policy.pt`` (TorchScript) or ``policy.onnx`` (needs onnxruntime)."""
    if not os.path.isfile(path):
        raise FileNotFoundError(f"exported policy {path!r} not found (run hfplp-export first)")
    if path.endswith(".onnx"):
        try:
            import onnxruntime as ort
        except ImportError as err:
            raise RuntimeError(f"{path}: running an ONNX policy needs onnxruntime (pip install onnxruntime), or use policy.pt") from err
        session = ort.InferenceSession(path, providers=["CPUExecutionProvider"])
        name = session.get_inputs()[0].name
        return lambda x: session.run(None, {name: x})[0]
    import torch

    module = torch.jit.load(path, map_location="cpu").eval()

    def run(x: np.ndarray) -> np.ndarray:
        with torch.inference_mode():
            return module(torch.from_numpy(x)).numpy()

    return run
