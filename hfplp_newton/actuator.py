"""The hybrid actuator's inputs as Warp arrays with zero-copy torch views, and the policy-action map."""

from __future__ import annotations

import numpy as np
import torch
import warp as wp

from .config import ActuatorCfg, ConfigError
from .deploy import reexpress_targets
from .kernels import compute_hybrid_torque
from .scene import RobotLayout

__all__ = ["ACTION_MODES", "HybridActuator"]

ACTION_MODES = {"hybrid": 2, "position": 1}
"""Action mode -> actions per joint: (q_ref, tau_ff) for HFPLP, q_ref alone for DreamWaQ."""

FEEDFORWARD_OFFSETS = ("none", "stance")


class HybridActuator:
    """Per-env PD gains, motor strength, targets and compensation torque of every actuated joint.

    All arrays have shape (envs, joints). ``q_ref``, ``tau_ff`` and ``delta_tau`` are written by the
    env once per policy step; the kernel reads them every substep.
    """

    def __init__(self, cfg: ActuatorCfg, layout: RobotLayout, num_envs: int, device: str):
        if cfg.mode not in ACTION_MODES:
            raise ConfigError(f"env.actuator.mode must be one of {sorted(ACTION_MODES)}, got {cfg.mode!r}")
        if cfg.feedforward_offset not in FEEDFORWARD_OFFSETS:
            raise ConfigError(f"env.actuator.feedforward_offset must be one of {list(FEEDFORWARD_OFFSETS)}, got {cfg.feedforward_offset!r}")
        if cfg.feedforward_offset != "none" and cfg.mode != "hybrid":
            raise ConfigError(f"env.actuator.feedforward_offset={cfg.feedforward_offset!r} needs mode 'hybrid' (tau_ff actions), got {cfg.mode!r}")
        if not 0.0 < cfg.pd_fraction <= 1.0:
            raise ConfigError(f"env.actuator.pd_fraction must be in (0, 1], got {cfg.pd_fraction}")
        if cfg.pd_fraction < 1.0 and cfg.mode != "hybrid":
            raise ConfigError(f"env.actuator.pd_fraction={cfg.pd_fraction} needs mode 'hybrid' (tau_ff actions), got {cfg.mode!r}")
        for name in ("kp", "kd", "position_scale", "clip_actions"):
            if getattr(cfg, name) < 0.0:
                raise ConfigError(f"env.actuator.{name} must be non-negative, got {getattr(cfg, name)}")
        self.cfg = cfg
        self.layout = layout
        self.num_envs = num_envs
        self.num_joints = len(layout.joint_names)
        self.num_actions = ACTION_MODES[cfg.mode] * self.num_joints
        shape = (num_envs, self.num_joints)

        def full(value: float) -> wp.array:
            return wp.full(shape, value, dtype=wp.float32, device=device)

        default = np.tile(layout.default_joint_pos, (num_envs, 1))
        self.wp_q_ref = wp.array(default, dtype=wp.float32, device=device)
        self.wp_tau_ff = full(0.0)
        self.wp_delta_tau = full(0.0)
        self.wp_kp = full(cfg.kp)
        self.wp_kd = full(cfg.kd)
        self.wp_motor_strength = full(1.0)
        self.wp_tau_max = wp.array(layout.torque_limits, dtype=wp.float32, device=device)
        self.wp_tau_applied = full(0.0)
        self.wp_limit_substeps = wp.zeros(shape, dtype=wp.int32, device=device)

        self.q_ref = wp.to_torch(self.wp_q_ref)
        self.tau_ff = wp.to_torch(self.wp_tau_ff)
        self.delta_tau = wp.to_torch(self.wp_delta_tau)
        self.kp = wp.to_torch(self.wp_kp)
        self.kd = wp.to_torch(self.wp_kd)
        self.motor_strength = wp.to_torch(self.wp_motor_strength)
        self.tau_max = wp.to_torch(self.wp_tau_max)
        self.tau_applied = wp.to_torch(self.wp_tau_applied)
        self.limit_substeps = wp.to_torch(self.wp_limit_substeps)
        """Substeps each joint's torque sat at its limit ``tau_max``, counted since creation (int32);
        an evaluation takes differences of it (torque saturation under payload)."""
        self.default_joint_pos = torch.as_tensor(layout.default_joint_pos, device=self.q_ref.device)
        self.tau_offset = torch.zeros(self.num_joints, device=self.q_ref.device)
        """The zero of tau_ff per joint [N·m] (``env.actuator.feedforward_offset``); set by the env."""
        self.kp_nominal = self.kp.clone()
        self.kd_nominal = self.kd.clone()
        """Per-env nominal gains; domain randomization scales them at each reset (a Kp sweep sets them)."""
        self.q_observed = torch.zeros(shape, device=self.q_ref.device)
        """The joint positions [rad] the policy observed for this step's action: the q of ``env.actuator.pd_fraction``'s
        split (written by the env before the actions are applied; unused at 1)."""

    def _policy_targets(self, actions: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor | None]:
        """The policy's own (q_ref, tau_ff) [rad, N·m] of (clipped) actions: q_default + s_q a_q and tau_offset +
        s_tau a_tau (None in position mode)."""
        clip, n = self.cfg.clip_actions, self.num_joints
        q_ref = self.default_joint_pos + self.cfg.position_scale * actions[:, :n].clamp(-clip, clip)
        if self.cfg.mode != "hybrid":
            return q_ref, None
        return q_ref, self.tau_offset + self.cfg.torque_scale * actions[:, n : 2 * n].clamp(-clip, clip)

    def motor_targets(self, actions: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor | None]:
        """The (q_ref, tau_ff) the motors get for ``actions``: the policy's own, split by ``env.actuator.pd_fraction``
        at ``q_observed`` (:func:`~hfplp_newton.deploy.reexpress_targets`) when it is below 1."""
        q_ref, tau_ff = self._policy_targets(actions)
        if self.cfg.pd_fraction < 1.0:
            q_ref, tau_ff = reexpress_targets(q_ref, tau_ff, self.q_observed, self.cfg.pd_fraction, self.cfg.kp)
        return q_ref, tau_ff

    def position_target(self, actions: torch.Tensor) -> torch.Tensor:
        """The motors' q_ref [rad] of (clipped) policy actions (:meth:`motor_targets`), without applying it."""
        return self.motor_targets(actions)[0]

    def apply_actions(self, actions: torch.Tensor) -> None:
        """Set the motors' targets (:meth:`motor_targets`) of policy actions; position mode leaves tau_ff."""
        q_ref, tau_ff = self.motor_targets(actions)
        self.q_ref.copy_(q_ref)
        if tau_ff is not None:
            self.tau_ff.copy_(tau_ff)

    def launch(self, joint_q: wp.array, joint_qd: wp.array, joint_f: wp.array) -> None:
        """Evaluate Eq. 6/9 for every env and joint, writing ``joint_f`` (one substep)."""
        lay = self.layout
        wp.launch(
            compute_hybrid_torque,
            dim=(self.num_envs, self.num_joints),
            inputs=[
                joint_q,
                joint_qd,
                self.wp_q_ref,
                self.wp_tau_ff,
                self.wp_delta_tau,
                self.wp_kp,
                self.wp_kd,
                self.wp_motor_strength,
                self.wp_tau_max,
                lay.coord_stride,
                lay.coord_offset,
                lay.dof_stride,
                lay.dof_offset,
            ],
            outputs=[joint_f, self.wp_tau_applied, self.wp_limit_substeps],
            device=self.wp_q_ref.device,
        )
