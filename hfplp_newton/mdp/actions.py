"""The recent actions of one action stream (the applied actions, or the policy's mean actions), for the
observation's last action and the terms on action differences (action_rate, smoothness)."""

from __future__ import annotations

import torch

__all__ = ["ActionHistory"]


class ActionHistory:
    """a_t, a_{t-1} and a_{t-2} per env, clipped to [-clip, clip] [action units].

    The buffers are fixed and updated in place, so the env-step CUDA graph reads and writes them; a
    reset zeroes an env's history (a fresh episode has no past actions).
    """

    def __init__(self, num_envs: int, num_actions: int, clip: float, device):
        self.clip = clip
        self.now, self.last, self.last_last = (torch.zeros(num_envs, num_actions, device=device) for _ in range(3))

    def push(self, actions: torch.Tensor) -> None:
        """Shift the history by one step and record ``actions`` (envs, num_actions) as a_t."""
        self.last_last.copy_(self.last)
        self.last.copy_(self.now)
        self.now.copy_(actions.clamp(-self.clip, self.clip))

    def reset(self, rows: torch.Tensor) -> None:
        """Zero the history of the envs where ``rows`` (envs, 1) is true."""
        for buf in (self.now, self.last, self.last_last):
            buf.masked_fill_(rows, 0.0)
