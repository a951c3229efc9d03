"""Go2 velocity tracking on Newton: actions -> hybrid actuator -> physics -> terms -> resets.

The data flow of one :meth:`LocomotionEnv.step`: the actions set the actuator targets, the
simulation advances one policy step (a Warp graph of actuator, disturbance and solver substeps),
the env reads the zero-copy state views, computes rewards and terminations, resets finished envs
and assembles the observation groups.
"""

from __future__ import annotations

import inspect
import math

import numpy as np
import torch
import warp as wp

from .config import ConfigError, EnvCfg
from .math import quat_rotate, quat_rotate_inv
from .mdp import terminations
from .mdp.actions import ActionHistory
from .mdp.commands import VelocityCommand
from .mdp.curriculum import RewardWeightRamp, TerrainCurriculum
from .mdp.episode_means import episode_means
from .mdp.observation_groups import ObservationGroups
from .mdp.odometry import CONTACT_FORCE_THRESHOLD, LegOdometry
from .mdp.randomization import randomize_actuator
from .mdp.resets import check_episode_config, reset_robot_state
from .mdp.rewards import REWARD_TERMS, advance_air_time
from .sim import Simulation
from .stance import stance_torques

__all__ = ["LocomotionEnv"]


_EAGER_WARMUP_STEPS = 2
"""Steps run eagerly before the env step is captured: kernels compile and lazy buffers are allocated."""


def _cloned(tensors: dict[str, torch.Tensor]) -> dict[str, torch.Tensor]:
    """Copies the caller may keep: the step graph overwrites its outputs in place on every replay."""
    return {k: v.clone() for k, v in tensors.items()}


class LocomotionEnv:
    """Vectorized Go2 environment; see :mod:`hfplp_newton.env` for the step order.

    Observation groups: ``policy`` (noisy history of o_t, H x 69 = 345 for HFPLP), ``critic``
    (noise-free o_t plus privileged terms), ``labels`` (disturbance-observer targets, SI units),
    ``proprio`` (noise-free o_t), ``estimator`` (base velocity [m/s], DreamWaQ's CENet target) and ``odometry``
    (the stance legs' odometry [m/s], ``mdp.odometry``, with the newest policy frame's sensor noise).
    The env never needs gradients: its public methods run under ``torch.inference_mode``.
    """

    def __init__(self, cfg: EnvCfg, device: str = "cpu"):
        self.cfg = cfg
        self.device = torch.device(device)
        check_episode_config(cfg)
        if cfg.commands.curriculum and not cfg.rewards.weights.get("tracking_lin_vel"):
            raise ConfigError("env.commands.curriculum judges the tracking_lin_vel reward, but its weight is 0 or missing")
        self.sim = Simulation(cfg, device)
        self.num_envs = n = cfg.num_envs
        self.dt = self.sim.dt
        self.max_episode_length = int(math.ceil(cfg.terminations.episode_length_s / self.dt))
        self._low_base_limit = max(1, math.ceil(cfg.terminations.min_base_height_s / self.dt - 1e-6))
        """Steps a base may stay below ``min_base_height`` before it counts as fallen."""
        self.num_actions = self.sim.actuator.num_actions
        self.generator = torch.Generator(device=self.device).manual_seed(cfg.seed)
        lay, dev = self.sim.layout, self.device

        self.default_joint_pos = torch.as_tensor(lay.default_joint_pos, device=dev)
        self.joint_limits = torch.as_tensor(lay.joint_limits, device=dev)
        self.commands_manager = VelocityCommand(cfg.commands, n, dev, self.generator)
        self.curriculum = (
            TerrainCurriculum(
                self.sim.terrain, cfg.terrain.size, n, cfg.terrain.max_init_level, cfg.terrain.curriculum, dev, self.generator
            )
            if self.sim.terrain is not None
            else None
        )
        self.env_origins = torch.zeros(n, 3, device=dev)
        self.env_origins[:, :2] = torch.as_tensor(self.sim.spawn_origins, dtype=torch.float32, device=dev)

        self.observation_groups = ObservationGroups(cfg.observations, dev, self.generator)
        self.reward_ramp = RewardWeightRamp(cfg.rewards.ramp_steps, cfg.rewards.weights, dev)
        self._reward_terms = self._bind_rewards()

        # foot geometry: the feet are spheres on the calf bodies
        model = self.sim.model
        shape_xf = model.shape_transform.numpy()[lay.foot_shapes]
        self._foot_offset = torch.as_tensor(shape_xf[:, :3], dtype=torch.float32, device=dev)
        self._foot_radius = torch.as_tensor(model.shape_scale.numpy()[lay.foot_shapes, 0], dtype=torch.float32, device=dev)
        com = model.body_com.numpy()[: lay.body_stride][lay.foot_bodies]
        self._foot_com = torch.as_tensor(com, dtype=torch.float32, device=dev)
        # a device index: a Python list would be uploaded on every step, which a CUDA graph cannot record
        self._foot_body_index = torch.as_tensor(lay.foot_bodies, dtype=torch.long, device=dev)
        self.leg_odometry = LegOdometry(model, lay, self._foot_offset, self._foot_radius,
                                        cfg.observations.odometry_contact_force, cfg.observations.odometry_frames,
                                        cfg.observations.odometry_fade_in_s)

        if cfg.actuator.feedforward_offset == "stance":
            # the nominal robot's stance (until 2026-12-25 world 0's randomized one: up to 0.96 N·m between a training
            # env, an evaluation and an export); MuJoCo's body 0 is the world, the robot's bodies follow
            feet = [(body + 1, self._foot_offset[k].cpu().numpy()) for k, body in enumerate(lay.foot_bodies)]
            tau = stance_torques(self.sim.nominal_mj_model(), lay.default_joint_pos, feet, cfg.rewards.base_height_target)
            self.sim.actuator.tau_offset.copy_(torch.as_tensor(tau, device=dev))
        self._init_height_scan()
        self._init_buffers()
        self.terminated = torch.zeros(n, dtype=torch.bool, device=self.device)
        self.non_finite = torch.zeros(n, dtype=torch.bool, device=self.device)
        """Worlds whose state turned non-finite in the last step (they are terminated and reset)."""
        self._steps = 0
        self._step_graph = None
        self._step_graph_key = None
        self.step_hook = None
        """``(obs) -> None``, run at the end of every step with the new observation groups, inside the
        recorded graph when the step is captured (and once more on the same obs before recording, so
        it must depend on obs alone): stage 2 computes its frozen base policy's action here."""
        self.log_counts_in_extras = False
        """Set by a logger that drops a step's ``log`` by a device-side count (``hfplp_newton.rl.episode_log``): the
        graphed step then returns every log with the number of episodes it averages over (``extras["log_counts"]``)
        instead of reading that number back to drop the empty ones itself."""
        if cfg.sim.capture_env_step and self.device.type != "cuda":
            raise ConfigError(f"env.sim.capture_env_step records a CUDA graph and needs a CUDA device, got {device!r}")
        self.initial_joint_q = self.sim.joint_q.clone()
        """Joint coordinates of the built scene: props restart from here at every reset."""
        self.reset()

    # ------------------------------------------------------------------------------------------
    # setup

    def _bind_rewards(self):
        rcfg = self.cfg.rewards
        for key, allowed in (("joint_tracking_target", ("sampled", "mean", "centered")), ("action_terms_target", ("sampled", "mean"))):
            if getattr(rcfg, key) not in allowed:
                raise ConfigError(f"env.rewards.{key} must be one of {list(allowed)}, got {getattr(rcfg, key)!r}")
        terms = []
        for name, weight in rcfg.weights.items():
            if name not in REWARD_TERMS:
                raise ConfigError(f"env.rewards.weights: unknown term {name!r}; available: {sorted(REWARD_TERMS)}")
            if weight == 0.0:
                continue
            fn = REWARD_TERMS[name]
            params = {p: getattr(rcfg, p) for p in list(inspect.signature(fn).parameters)[1:]}
            terms.append((name, fn, float(weight), params, self.reward_ramp.scale_of(name)))
        return terms

    def _init_height_scan(self) -> None:
        t = self.cfg.terrain
        xs = np.arange(t.scan_x[0], t.scan_x[1] + 1e-6, t.scan_spacing)
        ys = np.arange(t.scan_y[0], t.scan_y[1] + 1e-6, t.scan_spacing)
        points = np.stack(np.meshgrid(xs, ys, indexing="ij"), axis=-1).reshape(-1, 2).astype(np.float32)
        self._scan_points = wp.array(points, dtype=wp.vec2, device=self.sim.device)
        self._wp_scan = wp.zeros((self.num_envs, len(points)), dtype=wp.float32, device=self.sim.device)
        self.height_scan_values = wp.to_torch(self._wp_scan)

    def _init_buffers(self) -> None:
        n, dev, j = self.num_envs, self.device, self.sim.num_joints
        self._gravity_dir = torch.tensor([0.0, 0.0, -1.0], device=dev).expand(n, 3)
        zeros = lambda *shape: torch.zeros(*shape, device=dev)  # noqa: E731
        clip = self.cfg.actuator.clip_actions
        self.applied_actions = ActionHistory(n, self.num_actions, clip, dev)
        self.actions = self.applied_actions.now
        """The applied (clipped) actions of this step."""
        self.action_mean = zeros(n, self.num_actions)
        """The policy's mean action of this step (the applied action when none was given)."""
        on_mean = self.cfg.rewards.action_terms_target == "mean"
        self.mean_actions = ActionHistory(n, self.num_actions, clip, dev) if on_mean else None
        """The mean actions' history, kept for env.rewards.action_terms_target = "mean" only (else None)."""
        self.charged_actions = self.mean_actions if self.mean_actions is not None else self.applied_actions
        """The history that action_rate and smoothness charge."""
        self.last_joint_vel = zeros(n, j)
        self.last_lin_vel_w = zeros(n, 3)
        self.last_ang_vel_w = zeros(n, 3)
        self.episode_length_buf = torch.zeros(n, dtype=torch.long, device=dev)
        # steps since each env's reset: rsl-rl starts episode_length_buf at random offsets
        # (init_at_random_ep_len), so an episode can time out after fewer steps than its length
        self.episode_steps = torch.zeros(n, dtype=torch.long, device=dev)
        self.episode_judged = torch.zeros(n, dtype=torch.bool, device=dev)
        """Whether the terrain curriculum judges each env's episode when it ends: not the first after a (re)start."""
        self.low_base_steps = torch.zeros(n, dtype=torch.long, device=dev)
        """Consecutive steps the base has been below ``env.terminations.min_base_height``."""
        self.reset_buf = torch.ones(n, dtype=torch.bool, device=dev)
        self.time_out_buf = torch.zeros(n, dtype=torch.bool, device=dev)
        self.episode_sums = {name: zeros(n) for name, *_ in self._reward_terms}
        self.episode_vel_error = zeros(n)
        nf = len(self.sim.layout.foot_bodies)
        self.foot_air_time = zeros(n, nf)
        self.foot_touchdown = torch.zeros(n, nf, dtype=torch.bool, device=dev)
        self.foot_swing_time = zeros(n, nf)
        self._last_foot_contact = torch.zeros(n, nf, dtype=torch.bool, device=dev)
        self.obs_history: torch.Tensor | None = None
        self._refresh_state()

    # ------------------------------------------------------------------------------------------
    # state derived from the simulation views

    @property
    def commands(self) -> torch.Tensor:
        return self.commands_manager.command

    @property
    def uses_action_mean(self) -> bool:
        """Whether a reward term charges the policy's mean action (``step``'s ``action_mean``)."""
        r = self.cfg.rewards
        return r.joint_tracking_target in ("mean", "centered") or r.action_terms_target == "mean"

    def _refresh_state(self) -> None:
        sim, lay = self.sim, self.sim.layout
        base_q = sim.body_q[:, lay.base_body]
        base_qd = sim.body_qd[:, lay.base_body]
        self.base_pos = base_q[:, :3]
        self.base_quat = base_q[:, 3:7]
        lin_w, ang_w = base_qd[:, :3], base_qd[:, 3:6]
        self.base_lin_vel = quat_rotate_inv(self.base_quat, lin_w)
        self.base_ang_vel = quat_rotate_inv(self.base_quat, ang_w)
        self.projected_gravity = quat_rotate_inv(self.base_quat, self._gravity_dir)
        self.base_lin_acc = quat_rotate_inv(self.base_quat, (lin_w - self.last_lin_vel_w) / self.dt)
        self.base_ang_acc = quat_rotate_inv(self.base_quat, (ang_w - self.last_ang_vel_w) / self.dt)
        self.joint_pos = sim.joint_q[:, lay.joint_coords]
        self.joint_vel = sim.joint_qd[:, lay.joint_dofs]

        calf_q = sim.body_q[:, self._foot_body_index]
        calf_qd = sim.body_qd[:, self._foot_body_index]
        rot = calf_q[..., 3:7]
        self.foot_pos = calf_q[..., :3] + quat_rotate(rot, self._foot_offset.expand_as(calf_q[..., :3]))
        lever = self.foot_pos - (calf_q[..., :3] + quat_rotate(rot, self._foot_com.expand_as(calf_q[..., :3])))
        self.foot_vel = calf_qd[..., :3] + torch.cross(calf_qd[..., 3:6], lever, dim=-1)
        self.foot_height = self.foot_pos[..., 2] - self.sim.heights_at(self.foot_pos) - self._foot_radius
        self.foot_contact = sim.foot_contact_force[..., 2] > CONTACT_FORCE_THRESHOLD
        sim.height_scan(self._scan_points, self._wp_scan)
        force_w = sim.disturbance.force_ext + sim.payload_weight
        self.external_force_world = force_w
        self.external_force_base = quat_rotate_inv(self.base_quat, force_w)

    @property
    def base_height(self) -> torch.Tensor:
        """Base height above the mean terrain height under the scan [m], shape (envs,)."""
        return self.base_pos[:, 2] - self.height_scan_values.mean(dim=1)

    def soft_joint_limits(self, fraction: float) -> tuple[torch.Tensor, torch.Tensor]:
        mid = self.joint_limits.mean(dim=1)
        half = 0.5 * (self.joint_limits[:, 1] - self.joint_limits[:, 0]) * fraction
        return mid - half, mid + half

    # ------------------------------------------------------------------------------------------
    # observations

    def observation_layout(self, group: str = "policy") -> list[tuple[str, int, int]]:
        """(term, first column, width) of each term of one step of ``group``, in order.

        ``group`` is ``"policy"`` (one step o_t; the actor's input holds ``history_length`` of them,
        oldest first) or ``"privileged"`` (the terms the critic reads after one noise-free o_t).
        """
        return self.observation_groups.layout(self, group)

    def observed_joint_pos(self) -> torch.Tensor:
        """The joint positions (envs, joints) [rad] of the policy's newest frame, noise included: the q that the
        action now being decided on sees (``env.actuator.pd_fraction`` splits the targets at it)."""
        return self.default_joint_pos + self.observation_groups.newest_frame_term(self, self.obs_history, "joint_pos")

    def _compute_observations(self, reset_mask: torch.Tensor) -> dict[str, torch.Tensor]:
        obs, self.obs_history, frame_noise = self.observation_groups.compute(self, self.obs_history, reset_mask)
        obs["estimator"] = self.base_lin_vel.clone()
        obs["odometry"] = self.leg_odometry.observe(self, frame_noise, reset_mask)
        return obs

    def get_observations(self) -> dict[str, torch.Tensor]:
        if self._step_graph is not None:  # the graph overwrites self.obs in place
            return _cloned(self.obs)
        return self.obs

    # ------------------------------------------------------------------------------------------
    # stepping

    @torch.inference_mode()
    def step(self, actions: torch.Tensor, action_mean: torch.Tensor | None = None):
        """Apply ``actions`` (envs, num_actions) for one policy step.

        Args:
            actions: The sampled (applied) actions.
            action_mean: The policy's mean action, for terms that must not charge the exploration
                noise (``env.rewards.joint_tracking_target`` or ``action_terms_target`` = "mean");
                default: ``actions``.

        Returns:
            ``(obs, rewards, dones, extras)``: observation groups, reward (envs,), done flags (envs,)
            and extras with ``time_outs`` and episode ``log`` metrics, as rsl-rl expects.
        """
        if actions.shape != (self.num_envs, self.num_actions):
            raise ValueError(f"actions must have shape {(self.num_envs, self.num_actions)}, got {tuple(actions.shape)}")
        if action_mean is not None and action_mean.shape != actions.shape:
            raise ValueError(f"action_mean must have the shape of actions {tuple(actions.shape)}, got {tuple(action_mean.shape)}")
        if self.uses_action_mean:  # read inside the (graphed) step only
            self.action_mean.copy_(actions if action_mean is None else action_mean)
        self._steps += 1
        check_capacity = self._steps % self.cfg.sim.overflow_check_interval == 0
        judge_commands = self.cfg.commands.curriculum and self._steps % self.max_episode_length == 0
        if self.cfg.sim.capture_env_step and not (check_capacity or judge_commands) and self._steps > _EAGER_WARMUP_STEPS:
            return self._replay_step(actions)
        obs, rewards, dones, time_outs, log, count = self._step_body(actions, graphed=False)
        if check_capacity:
            count = self.sim.check_contact_capacity()  # counts dropped contacts, or raises
            log = {**log, "Metrics/contact_overflows": torch.tensor(float(count), device=self.device)}
        if self._step_graph is not None:
            self._step_graph.pins.restore()  # the graph reads the pinned buffers
            obs = _cloned(self.obs)
        return obs, rewards, dones, {"time_outs": time_outs, "log": log}

    def _step_body(self, actions: torch.Tensor, graphed: bool):
        """The device work of one step. ``graphed``: no host synchronization, so every env goes
        through the (masked) reset and the episode log divides by a device-side count."""
        self.applied_actions.push(actions)
        if self.mean_actions is not None:
            self.mean_actions.push(self.action_mean)
        self.last_joint_vel.copy_(self.joint_vel)
        lay = self.sim.layout
        self.last_lin_vel_w.copy_(self.sim.body_qd[:, lay.base_body, :3])
        self.last_ang_vel_w.copy_(self.sim.body_qd[:, lay.base_body, 3:6])
        if self.cfg.actuator.pd_fraction < 1.0:  # the q the action was decided on
            self.sim.actuator.q_observed.copy_(self.observed_joint_pos())
        self.sim.actuator.apply_actions(self.actions)

        self.sim.step(use_graph=not graphed)  # a Warp graph cannot nest in the torch graph: record its launches
        self.episode_length_buf += 1
        self.episode_steps += 1
        self._refresh_state()
        self.foot_air_time, self.foot_touchdown, self.foot_swing_time = advance_air_time(
            self.foot_air_time, self._last_foot_contact, self.foot_contact, self.dt
        )
        self._last_foot_contact = self.foot_contact

        self.terminated = self._check_terminations()
        rewards = self._compute_rewards()
        self.reward_ramp.advance()
        self.commands_manager.advance(self.dt)
        self.reset_buf = self.terminated | self.time_out_buf
        if graphed:
            count = self.reset_buf.sum()
            log = episode_means(self, self.reset_buf, count.clamp(min=1))
            self._reset_envs(self.reset_buf)
        else:
            count = int(self.reset_buf.sum())  # the eager step's one host synchronization
            log = episode_means(self, self.reset_buf, count) if count else {}
            if count:
                self._reset_envs(self.reset_buf)
        self.obs = self._compute_observations(self.reset_buf)
        if self.step_hook is not None:
            self.step_hook(self.obs)
        return self.obs, rewards, self.reset_buf.clone(), self.time_out_buf.clone(), log, count

    def _replay_step(self, actions: torch.Tensor):
        """:meth:`step` as one CUDA graph (``env.sim.capture_env_step``), recorded again when a
        host-side switch the step branches on has changed."""
        key = (self.sim.disturbance.active, self.commands_manager.fixed is None, self.step_hook)
        if self._step_graph is None or self._step_graph_key != key:
            from .step_graph import EnvStepGraph

            self._step_graph = None  # free the old graph's memory pool first
            owners = [self, self.commands_manager, self.sim, self.sim.actuator, self.sim.disturbance, self.reward_ramp,
                      self.applied_actions]
            owners += [o for o in (self.mean_actions, self.curriculum) if o is not None]
            hook = self.step_hook
            self._step_graph = EnvStepGraph(
                self.sim.device, owners, [self.generator], lambda a: self._step_body(a, graphed=True), actions,
                warmup=(lambda: hook(self.obs)) if hook is not None else None,  # the hook is a function of obs
            )
            self._step_graph_key = key
        obs, rewards, dones, time_outs, log, count = self._step_graph.replay(actions)
        if self.log_counts_in_extras:
            extras = {"time_outs": time_outs.clone(), "log": _cloned(log), "log_counts": count.clone()}
        else:  # the one host synchronization: rsl-rl logs only finished episodes
            extras = {"time_outs": time_outs.clone(), "log": _cloned(log) if int(count) else {}}
        return _cloned(obs), rewards.clone(), dones.clone(), extras

    def _check_terminations(self) -> torch.Tensor:
        tcfg = self.cfg.terminations
        self.time_out_buf = self.episode_length_buf >= self.max_episode_length
        terminated = terminations.base_tilted(self, tcfg.max_tilt)
        if tcfg.base_contact:
            terminated |= terminations.base_on_terrain(self)
        if tcfg.min_base_height > 0.0:
            terminated |= terminations.base_low(self, tcfg.min_base_height, self._low_base_limit)
        self.non_finite = terminations.state_non_finite(self)
        return terminated | self.non_finite

    def _compute_rewards(self) -> torch.Tensor:
        total = torch.zeros(self.num_envs, device=self.device)
        after_clip = torch.zeros(self.num_envs, device=self.device)
        for name, fn, weight, params, ramp in self._reward_terms:
            value = fn(self, **params) * (weight * self.dt)
            if ramp is not None:
                value = value * ramp
            self.episode_sums[name] += value
            if name == "termination":
                after_clip += value
            else:
                total += value
        if self.cfg.rewards.only_positive:
            # legged_gym: clip the sum at zero, then add the termination penalty so that falling still costs
            total = total.clamp(min=0.0)
        total += after_clip
        self.episode_vel_error += (self.commands[:, :2] - self.base_lin_vel[:, :2]).norm(dim=1)
        return total

    # ------------------------------------------------------------------------------------------
    # resets

    @torch.inference_mode()
    def reset(self) -> dict[str, torch.Tensor]:
        """Reset every env and return the first observations."""
        mask = torch.ones(self.num_envs, dtype=torch.bool, device=self.device)
        self._reset_envs(mask, first=True)
        self.obs_history = None
        self.obs = self._compute_observations(mask)
        return self.obs

    def start_curricula(self) -> None:
        """A fresh training run: the force curriculum and the reward ramps (if any) start at zero."""
        self.sim.disturbance.start_curriculum()
        self.reward_ramp.start()

    def curriculum_state(self) -> dict[str, dict[str, torch.Tensor]]:
        """Terrain levels, command ranges, the force curriculum and the reward ramps: the training
        progress a checkpoint keeps for ``--resume``."""
        state = {"commands": self.commands_manager.state_dict(), "disturbance": self.sim.disturbance.state_dict(),
                 "rewards": self.reward_ramp.state_dict()}
        if self.curriculum is not None:
            state["terrain"] = self.curriculum.state_dict()
        return state

    def load_curriculum_state(self, state: dict[str, dict[str, torch.Tensor]]) -> None:
        """Restore :meth:`curriculum_state`; each env moves to its restored level at its next reset
        (:meth:`reset` moves them all at once).

        Raises:
            ValueError: If the state does not fit this env (number of envs, terrain rows, missing terrain).
        """
        if "terrain" in state:
            if self.curriculum is None:
                raise ValueError("the checkpoint has terrain levels but this env has no terrain curriculum (plane?)")
            self.curriculum.load_state_dict(state["terrain"])
        self.commands_manager.load_state_dict(state["commands"])
        if "disturbance" in state:  # checkpoints from before the force curriculum lack it
            self.sim.disturbance.load_state_dict(state["disturbance"])
        if "rewards" in state:  # and those from before the reward ramps
            self.reward_ramp.load_state_dict(state["rewards"])

    @torch.inference_mode()
    def reset_envs(self, env_ids: torch.Tensor) -> None:
        """Reset the given envs (indices or a boolean mask) and refresh the observations."""
        mask = torch.zeros(self.num_envs, dtype=torch.bool, device=self.device)
        mask[torch.as_tensor(env_ids, device=self.device)] = True
        self._reset_envs(mask)
        self.obs = self._compute_observations(mask)

    def _reset_envs(self, mask: torch.Tensor, first: bool = False) -> None:
        # Masked writes only (no boolean indexing): they need no host synchronization on the GPU.
        if self.curriculum is not None:
            if not first:
                distance = (self.base_pos[:, :2] - self.env_origins[:, :2]).norm(dim=1)
                commanded = self.commands[:, :2].norm(dim=1) * self.cfg.terminations.episode_length_s
                self.curriculum.update(mask & self.episode_judged, distance, commanded)
            # the first episode after a (re)start is not judged: rsl-rl begins it at a random offset
            # (init_at_random_ep_len), so it ends early and all the first episodes at once. Judged, the shortened ones
            # could be demoted but hardly promoted, and each resume cost the curriculum 0.07-0.12 of a level
            # (tools/experiments/resume_dip.py)
            self.episode_judged.masked_fill_(mask, not first)
            self.env_origins.copy_(torch.where(mask[:, None], self.curriculum.origins(), self.env_origins))
        reset_robot_state(self, mask)
        if self.cfg.commands.curriculum and not first and self._steps % self.max_episode_length == 0:
            # legged_gym: judged once per episode length, on the envs that reset at that step
            weight = self.cfg.rewards.weights["tracking_lin_vel"]
            self.commands_manager.update_curriculum(
                mask, self.episode_sums["tracking_lin_vel"] / self.max_episode_length, weight * self.dt
            )
        self.commands_manager.resample(mask)
        self.sim.disturbance.reset(mask)
        randomize_actuator(self.sim.actuator, mask, self.cfg.domain_rand, self.generator)
        rows = mask[:, None]
        self.applied_actions.reset(rows)
        if self.mean_actions is not None:
            self.mean_actions.reset(rows)
        self.episode_length_buf.masked_fill_(mask, 0)
        self.episode_steps.masked_fill_(mask, 0)
        self.low_base_steps.masked_fill_(mask, 0)
        for sums in self.episode_sums.values():
            sums.masked_fill_(mask, 0.0)
        self.episode_vel_error.masked_fill_(mask, 0.0)
        self.foot_air_time.masked_fill_(rows, 0.0)
        self._last_foot_contact = self._last_foot_contact & ~rows
        # a fresh episode has no past: zero finite differences
        lay, sim = self.sim.layout, self.sim
        for last, now in (
            (self.last_joint_vel, sim.joint_qd[:, lay.joint_dofs]),
            (self.last_lin_vel_w, sim.body_qd[:, lay.base_body, :3]),
            (self.last_ang_vel_w, sim.body_qd[:, lay.base_body, 3:6]),
        ):
            last.copy_(torch.where(rows, now, last))
        self._refresh_state()
