"""Stage 2 (paper Sec. IV-B, IV-C-2): the neural disturbance observer (DO) and the DAAC actor.

DO: MLP1 maps the observation history to [a_b, w_dot_b, F_c] (18), MLP2 maps [o_t, those 18]
(87 for HFPLP) to F_ext (3); both have ReLU hidden layers [256, 128, 64] and regress the
simulator's labels. DAAC: an MLP policy on o_daac = [o_t, F_ext_hat, a_base] (96 for HFPLP) that
outputs the compensation torque delta_tau (12), added in the actuator kernel (Eq. 9).
"""

from __future__ import annotations

import copy

import torch
import torch.nn as nn
import torch.nn.functional as F
from rsl_rl.models import MLPModel
from rsl_rl.modules import MLP
from tensordict import TensorDict

from .models import ExportInterface

__all__ = ["DAACActor", "DisturbanceObserver"]

LABEL_DIMS = {"base_lin_acc": 3, "base_ang_acc": 3, "foot_contact_forces": 12, "external_force": 3}
"""The ``labels`` observation group, in order: MLP1's 18 targets, then F_ext."""

LABEL_SCALE = torch.tensor([0.1] * 6 + [0.01] * 12 + [0.01] * 3)
"""Brings accelerations [m/s^2, rad/s^2] and forces [N] to order one for the regression."""


class DisturbanceObserver(nn.Module):
    """GM-inspired neural disturbance observer (two concatenated MLPs)."""

    def __init__(self, history_dim: int, obs_dim: int, hidden_dims: tuple[int, ...] = (256, 128, 64)):
        super().__init__()
        self.obs_dim = obs_dim
        self.mlp1 = MLP(history_dim, 18, list(hidden_dims), "relu")
        self.mlp2 = MLP(obs_dim + 18, 3, list(hidden_dims), "relu")
        self.register_buffer("label_scale", LABEL_SCALE.clone())

    def forward(self, history: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
        """Scaled estimates: ([a_b, w_dot_b, F_c] x scale, F_ext x scale), from the history (newest last)."""
        dynamics = self.mlp1(history)
        force = self.mlp2(torch.cat([history[:, -self.obs_dim :], dynamics], dim=-1))
        return dynamics, force

    def external_force(self, history: torch.Tensor) -> torch.Tensor:
        """F_ext_hat in the base frame [N]."""
        return self.forward(history)[1] / self.label_scale[18:]

    def loss(self, history: torch.Tensor, labels: torch.Tensor) -> dict[str, torch.Tensor]:
        """MSE of both MLPs against the scaled labels (envs, 21)."""
        target = labels * self.label_scale
        dynamics, force = self.forward(history)
        dyn_loss = F.mse_loss(dynamics, target[:, :18])
        force_loss = F.mse_loss(force, target[:, 18:])
        return {"total": dyn_loss + force_loss, "dynamics": dyn_loss, "force": force_loss}


class DAACActor(MLPModel):
    """rsl-rl policy for DAAC: input [o_t, F_ext_hat, a_base]; the DO is trained on its own loss.

    Observation groups (``obs_groups[obs_set]``): the history group first (newest o_t last), then
    the base policy's action group. With ``use_observer=False`` (HFPLP-DAAC w/o DO) the input is
    [o_t, a_base] and no observer exists.
    """

    def __init__(
        self,
        obs: TensorDict,
        obs_groups: dict[str, list[str]],
        obs_set: str,
        output_dim: int,
        history_length: int = 5,
        use_observer: bool = True,
        observer_hidden_dims: tuple[int, ...] | list[int] = (256, 128, 64),
        label_group: str = "labels",
        **kwargs,
    ):
        groups = obs_groups[obs_set]
        if len(groups) != 2:
            raise ValueError(f"DAACActor needs two observation groups (history, base action), got {groups}")
        history_dim = obs[groups[0]].shape[-1]
        if history_dim % history_length != 0:
            raise ValueError(f"history size {history_dim} is not a multiple of history_length {history_length}")
        self.frame_dim = history_dim // history_length
        self.action_dim = obs[groups[1]].shape[-1]
        self.use_observer = use_observer
        self.label_group = label_group
        super().__init__(obs, obs_groups, obs_set, output_dim, **kwargs)
        self.observer = DisturbanceObserver(history_dim, self.frame_dim, tuple(observer_hidden_dims)) if use_observer else None

    def _get_latent_dim(self) -> int:
        return self.frame_dim + (3 if self.use_observer else 0) + self.action_dim

    def split(self, obs: TensorDict) -> tuple[torch.Tensor, torch.Tensor]:
        history_group, action_group = self.obs_groups
        return obs[history_group], obs[action_group]

    def get_latent(self, obs: TensorDict, masks=None, hidden_state=None) -> torch.Tensor:
        history, base_action = self.split(obs)
        parts = [history[:, -self.frame_dim :]]
        if self.observer is not None:
            with torch.no_grad():
                parts.append(self.observer.external_force(history) * 0.01)
        parts.append(base_action)
        return self.obs_normalizer(torch.cat(parts, dim=-1))

    def update_normalization(self, obs: TensorDict) -> None:
        if self.obs_normalization:
            with torch.no_grad():
                self.obs_normalizer.update(self.get_latent(obs))  # type: ignore[union-attr]

    # auxiliary learning (see hfplp_newton.rl.ppo.AuxiliaryPPO)
    def auxiliary_module(self) -> nn.Module | None:
        return self.observer

    def auxiliary_dataset(self, storage) -> tuple[torch.Tensor, ...]:
        obs = storage.observations
        history, _ = self.split(obs)
        return history.flatten(0, 1), obs[self.label_group].flatten(0, 1)

    def auxiliary_loss(self, history: torch.Tensor, labels: torch.Tensor) -> dict[str, torch.Tensor]:
        return self.observer.loss(history, labels)

    def as_jit(self) -> nn.Module:
        return _DAACExport(self)

    def as_onnx(self, verbose: bool) -> nn.Module:
        return _DAACExport(self)


class _NoObserver(nn.Module):
    """HFPLP-DAAC w/o DO's stand-in: a zero-width force estimate, so the export has one code path
    (TorchScript compiles both sides of a branch, and an ``nn.Identity`` has no ``external_force``)."""

    def external_force(self, history: torch.Tensor) -> torch.Tensor:
        return history[:, :0]


class _DAACExport(ExportInterface, nn.Module):
    """[history, base action] (concatenated) -> delta_tau, for TorchScript and ONNX."""

    def __init__(self, model: DAACActor):
        super().__init__()
        self.observer = copy.deepcopy(model.observer) if model.observer is not None else _NoObserver()
        self.obs_normalizer = copy.deepcopy(model.obs_normalizer)
        self.mlp = copy.deepcopy(model.mlp)
        self.deterministic_output = model.distribution.as_deterministic_output_module()
        self.frame_dim = model.frame_dim
        self.history_dim = model.obs_dim - model.action_dim
        self.input_size = model.obs_dim

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        history, base_action = x[:, : self.history_dim], x[:, self.history_dim :]
        parts = [history[:, -self.frame_dim :], self.observer.external_force(history) * 0.01, base_action]
        out = self.mlp(self.obs_normalizer(torch.cat(parts, dim=-1)))
        return self.deterministic_output(out)
