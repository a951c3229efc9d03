"""Stage-2 environment: a frozen base policy (HFPLP or DreamWaQ) is part of the dynamics.

The learner's action is DAAC's compensation torque delta_tau = torque_scale * a (12), written to the
actuator's ``delta_tau`` input, so the applied torque is clamp(tau_base + delta_tau) (paper Eq. 9).
At every step the base policy acts on its own observation; its action joins the observation groups
as ``base_action`` (a_hfp in o_daac).

The base policy runs as the env's ``step_hook``, at the end of each env step: with
``env.sim.capture_env_step`` its forward pass is recorded in the env-step CUDA graph with the physics,
so stage 2 launches no more per step than stage 1.
"""

from __future__ import annotations

import torch
from tensordict import TensorDict

from .config import ConfigError
from .deploy import DAAC_CLIP_ACTIONS
from .env import LocomotionEnv
from .rl.vecenv import episode_length_of

__all__ = ["CompensationEnv"]


class CompensationEnv:
    """Wraps a :class:`LocomotionEnv` whose actions come from ``base_policy``.

    Args:
        env: The locomotion env, configured as the base policy was trained (its obs layout).
        base_policy: Callable TensorDict -> base actions; frozen (no gradients, eval mode). It must be
            free of host synchronizations when the env step is captured (an rsl-rl actor is).
        torque_scale: delta_tau = torque_scale * action [N·m].
        clip_actions: Bound on the raw DAAC action.
    """

    def __init__(self, env: LocomotionEnv, base_policy, torque_scale: float, clip_actions: float = DAAC_CLIP_ACTIONS):
        if torque_scale <= 0.0:
            raise ConfigError(f"daac.torque_scale must be positive, got {torque_scale}")
        self.env = env
        self.base_policy = base_policy
        for p in getattr(base_policy, "parameters", lambda: [])():
            p.requires_grad_(False)
        if hasattr(base_policy, "eval"):
            base_policy.eval()
        self.torque_scale = torque_scale
        self.clip_actions = clip_actions
        self.num_envs = env.num_envs
        self.num_actions = env.sim.num_joints
        self.max_episode_length = env.max_episode_length
        self.device = env.device
        self.cfg = env.cfg
        self.delta_tau = env.sim.actuator.delta_tau
        with torch.inference_mode():
            self.base_action = self._base_action_of(env.obs).clone()
        """The base policy's action for the current observation; one buffer, rewritten in place."""
        env.step_hook = self._write_base_action

    def __getattr__(self, name: str):
        # everything else (commands, state views, sim) is the wrapped env's
        return getattr(self.env, name)

    episode_length_buf = episode_length_of("env")

    def _base_action_of(self, obs: dict[str, torch.Tensor]) -> torch.Tensor:
        return self.base_policy(TensorDict(dict(obs), batch_size=[self.num_envs]))

    def _write_base_action(self, obs: dict[str, torch.Tensor]) -> None:
        self.base_action.copy_(self._base_action_of(obs))

    def _with_base_action(self, obs: dict[str, torch.Tensor]) -> dict[str, torch.Tensor]:
        # a copy: the next step overwrites base_action in place (inside the graph when it is captured)
        return {**obs, "base_action": self.base_action.clone()}

    def get_observations(self) -> dict[str, torch.Tensor]:
        return self._with_base_action(self.env.get_observations())

    @torch.inference_mode()
    def reset(self) -> dict[str, torch.Tensor]:
        self.env.reset()
        self.delta_tau.zero_()
        self._write_base_action(self.env.obs)
        return self.get_observations()

    @torch.inference_mode()
    def reset_envs(self, env_ids: torch.Tensor) -> None:
        """Reset the given envs and refresh the observations and the base action."""
        self.env.reset_envs(env_ids)
        self._write_base_action(self.env.obs)

    @torch.inference_mode()
    def step(self, actions: torch.Tensor):
        """Apply DAAC's ``actions`` (envs, 12) on top of the base policy's action for one policy step."""
        if actions.shape != (self.num_envs, self.num_actions):
            raise ValueError(f"actions must have shape {(self.num_envs, self.num_actions)}, got {tuple(actions.shape)}")
        self.delta_tau.copy_(self.torque_scale * actions.clamp(-self.clip_actions, self.clip_actions))
        obs, rewards, dones, extras = self.env.step(self.base_action)
        return self._with_base_action(obs), rewards, dones, extras
