"""Evaluation rollouts: a trained policy in a nominal env, with per-step hooks and recorded traces."""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np
import torch
from tensordict import TensorDict

from ..config import TaskCfg

__all__ = ["EvalPolicy", "Trace", "heading_hold_yaw_rate", "load_eval_policy", "nominal_overrides", "run_trial"]


def nominal_overrides(num_envs: int, seed: int, terrain: str = "plane") -> list[str]:
    """Config overrides of an evaluation: no domain randomization, no random forces, fixed seed."""
    return [
        f"env.num_envs={num_envs}",
        f"env.seed={seed}",
        f"env.terrain.kind={terrain}",
        "env.disturbance.enabled=false",
        "env.domain_rand.friction=[1.0, 1.0]",
        "env.domain_rand.added_mass=[0.0, 0.0]",
        "env.domain_rand.com_shift=[0.0, 0.0]",
        "env.domain_rand.motor_strength=[1.0, 1.0]",
        "env.domain_rand.kp_factor=[1.0, 1.0]",
        "env.domain_rand.kd_factor=[1.0, 1.0]",
        "env.domain_rand.joint_damping=[0.0, 0.0]",
        "env.domain_rand.joint_friction=[0.0, 0.0]",
        "env.domain_rand.armature_factor=[1.0, 1.0]",
        "env.terminations.episode_length_s=1000.0",
        "env.commands.resampling_time_s=1000.0",
    ]


@dataclass
class EvalPolicy:
    """A trained variant ready to roll out: its env (stage 1 or DAAC-wrapped) and deterministic policy."""

    name: str
    cfg: TaskCfg
    env: object
    policy: Callable

    @property
    def base(self):
        """The underlying :class:`~hfplp_newton.env.LocomotionEnv`."""
        return getattr(self.env, "env", self.env)

    def act(self, obs: dict[str, torch.Tensor]) -> torch.Tensor:
        return self.policy(TensorDict(dict(obs), batch_size=[self.env.num_envs]))


def load_eval_policy(name: str, checkpoint: str, device: str, overrides: list[str]) -> EvalPolicy:
    """Build the env of ``checkpoint``'s run with evaluation ``overrides`` and load its policy."""
    from ..rl.policy import load_policy, load_run_config
    from ..tasks import make_env

    cfg, ckpt = load_run_config(checkpoint, overrides, device)
    env = make_env(cfg, device)
    policy, _ = load_policy(cfg, ckpt, env, device)
    return EvalPolicy(name, cfg, env, policy)


@dataclass
class Trace:
    """Per-step records of a trial, each array (steps, envs, ...)."""

    time: np.ndarray
    command: np.ndarray
    base_lin_vel: np.ndarray
    base_pos: np.ndarray
    fell: np.ndarray
    """(envs,) whether each env fell during the trial."""
    alive: np.ndarray
    """(steps, envs) before the first fall."""
    extra: dict[str, np.ndarray] = field(default_factory=dict)


def heading_hold_yaw_rate(yaw: torch.Tensor, target: torch.Tensor, gain: float = 0.5, limit: float = 1.0) -> torch.Tensor:
    """legged_gym's heading command: yaw rate [rad/s] = clip(gain * wrap(target - yaw), -limit, limit)."""
    error = torch.atan2(torch.sin(target - yaw), torch.cos(target - yaw))
    return (gain * error).clamp(-limit, limit)


def run_trial(
    ev: EvalPolicy,
    seconds: float,
    command: Callable[[float], tuple[float, float, float]],
    on_step: Callable[[EvalPolicy, float], None] | None = None,
    record: dict[str, Callable[[EvalPolicy], torch.Tensor]] | None = None,
    hold_heading: bool = True,
) -> Trace:
    """Roll out ``seconds`` of ``ev`` from a reset, holding ``command(t)``; ``on_step(ev, t)`` runs before each step.

    With ``hold_heading``, a zero yaw-rate command becomes :func:`heading_hold_yaw_rate` toward the
    start heading, as an operator keeps the robot on its path (legged_gym's heading command): the
    policies track base-frame velocities, and an uncorrected heading drift would count as lateral
    displacement. A fallen env is not reset (its episode is long); it is marked and excluded from the metrics.
    """
    from ..math import yaw_of

    env, base = ev.env, ev.base
    obs = env.reset()
    start_heading = yaw_of(base.base_quat).clone()
    steps = int(round(seconds / base.dt))
    rec = {k: [] for k in (record or {})}
    cmd_t, vel_t, pos_t, alive_t = [], [], [], []
    fallen = torch.zeros(base.num_envs, dtype=torch.bool, device=base.device)
    with torch.inference_mode():
        for k in range(steps):
            t = k * base.dt
            cmd = torch.as_tensor(command(t), dtype=torch.float32, device=base.device).expand(base.num_envs, 3).clone()
            if hold_heading:
                steer = heading_hold_yaw_rate(yaw_of(base.base_quat), start_heading)
                cmd[:, 2] = torch.where(cmd[:, 2] == 0.0, steer, cmd[:, 2])
            base.commands_manager.set_fixed(cmd)
            if on_step is not None:
                on_step(ev, t)
            obs, _, done, extras = env.step(ev.act(obs))
            fallen |= done & ~extras["time_outs"]
            cmd_t.append(base.commands.cpu().numpy().copy())
            vel_t.append(base.base_lin_vel.cpu().numpy().copy())
            pos_t.append(base.base_pos.cpu().numpy().copy())
            alive_t.append((~fallen).cpu().numpy().copy())
            for key, fn in (record or {}).items():
                rec[key].append(fn(ev).detach().cpu().numpy().copy())
    return Trace(
        time=np.arange(steps) * base.dt,
        command=np.stack(cmd_t),
        base_lin_vel=np.stack(vel_t),
        base_pos=np.stack(pos_t),
        fell=fallen.cpu().numpy(),
        alive=np.stack(alive_t),
        extra={k: np.stack(v) for k, v in rec.items()},
    )
