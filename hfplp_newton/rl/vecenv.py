"""rsl-rl ``VecEnv`` adapter: observation groups as a ``TensorDict``."""

from __future__ import annotations

import torch
from rsl_rl.env import VecEnv
from tensordict import TensorDict

from ..env import LocomotionEnv

__all__ = ["RslRlVecEnv", "episode_length_of"]


def episode_length_of(inner: str) -> property:
    """A read-write ``episode_length_buf`` that is the wrapped env's (rsl-rl assigns it at start)."""

    def get(self) -> torch.Tensor:
        return getattr(self, inner).episode_length_buf

    def set(self, value: torch.Tensor) -> None:
        getattr(self, inner).episode_length_buf = value

    return property(get, set, doc="Steps since each env's reset (the wrapped env's buffer).")


class RslRlVecEnv(VecEnv):
    """Wraps a :class:`LocomotionEnv` (or anything with its step/reset/observation interface)."""

    def __init__(self, env: LocomotionEnv, cfg: dict | None = None):
        self.env = env
        self.num_envs = env.num_envs
        self.num_actions = env.num_actions
        self.max_episode_length = env.max_episode_length
        self.device = env.device
        self.cfg = cfg if cfg is not None else {}
        self.action_mean_source = None
        """``() -> Tensor``: the policy's mean action of the step being taken (set by the runner when
        a reward term must not charge the exploration noise); passed on to a :class:`LocomotionEnv`."""

    episode_length_buf = episode_length_of("env")

    def _wrap(self, obs: dict[str, torch.Tensor]) -> TensorDict:
        return TensorDict(dict(obs), batch_size=[self.num_envs], device=self.device)

    def get_observations(self) -> TensorDict:
        return self._wrap(self.env.get_observations())

    def step(self, actions: torch.Tensor) -> tuple[TensorDict, torch.Tensor, torch.Tensor, dict]:
        if self.action_mean_source is not None:
            obs, rewards, dones, extras = self.env.step(actions, action_mean=self.action_mean_source())
        else:
            obs, rewards, dones, extras = self.env.step(actions)
        return self._wrap(obs), rewards, dones.long(), extras

    def curriculum_state(self) -> dict:
        return self.env.curriculum_state()

    def load_curriculum_state(self, state: dict) -> None:
        """Restore the env's curricula and reset every env (through the outermost wrapper's reset), so
        each starts on its restored level."""
        self.env.load_curriculum_state(state)
        self.env.reset()
