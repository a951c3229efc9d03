"""Actor models plugged into rsl-rl through ``class_name``.

:class:`DreamWaQActor` is DreamWaQ's policy (Nahrendra et al. 2023): a context-aided estimator
network (CENet, a beta-VAE over the observation history) estimates the base velocity and a latent
context; the policy acts on the current observation, the estimated velocity and the latent.
"""

from __future__ import annotations

import torch
import torch.nn as nn
import torch.nn.functional as F
from rsl_rl.models import MLPModel
from rsl_rl.modules import MLP
from tensordict import TensorDict

__all__ = ["CENet", "DreamWaQActor", "ExportInterface", "PDFractionMLPModel", "SkipMLP"]


class SkipMLP(MLP):
    """rsl-rl's MLP plus a fixed linear map of its input: ``mlp(x) + x skip_weight^T``.

    The skip is a buffer, not a parameter: PPO does not train it, and every caller of the model's ``mlp`` (its
    forward, rsl-rl's exporters, the graphed update) includes it. At zero it is rsl-rl's MLP.
    """

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        y = x
        for layer in self:  # nn.Sequential's forward, which TorchScript cannot reach through super()
            y = layer(y)
        return y + x @ self.skip_weight.T


class PDFractionMLPModel(MLPModel):
    """rsl-rl's ``MLPModel`` whose ``mlp`` is a :class:`SkipMLP`: the actor of an HFPLP policy re-expressed to send
    ``pd_fraction`` of its PD error (:func:`hfplp_newton.rl.reparam.reexpress_pd_fraction` sets the weights).

    ``pd_fraction`` is recorded in the config, so a fine-tune from a policy trained with it needs no new
    re-expression; the model itself only holds the skip (zero until the re-expression fills it).
    """

    def __init__(self, *args, pd_fraction: float = 1.0, **kwargs) -> None:
        super().__init__(*args, **kwargs)
        if not 0.0 < pd_fraction <= 1.0:
            raise ValueError(f"train.actor.pd_fraction must be in (0, 1], got {pd_fraction}")
        self.pd_fraction = pd_fraction
        first, last = self.mlp[0], [m for m in self.mlp if isinstance(m, nn.Linear)][-1]
        self.mlp.__class__ = SkipMLP
        self.mlp.register_buffer("skip_weight", torch.zeros(last.out_features, first.in_features))


class ExportInterface:
    """What rsl-rl's JIT and ONNX exporters call on an export module besides ``forward``.

    Subclasses (``nn.Module`` too) set ``input_size``: the width of the flat observation input.
    """

    is_recurrent = False

    @torch.jit.export
    def reset(self) -> None:
        pass

    def get_dummy_inputs(self) -> tuple[torch.Tensor]:
        return (torch.zeros(1, self.input_size),)

    @property
    def input_names(self) -> list[str]:
        return ["obs"]

    @property
    def output_names(self) -> list[str]:
        return ["actions"]


class CENet(nn.Module):
    """beta-VAE over the observation history: encoder -> (mu, logvar) of [v (3), z (latent)]; decoder -> o_{t+1}.

    Args:
        history_dim: Flattened history size (H x obs).
        obs_dim: Size of one observation (the decoder's output).
        latent_dim: Size of the context latent z.
        encoder_dims: Hidden sizes of the encoder.
        decoder_dims: Hidden sizes of the decoder.
        beta: Weight of the KL term.
        detach_velocity: Decode o_{t+1} from [v_hat detached, z], with v_hat the encoder's mean, so that the
            velocity estimate learns from its own MSE alone. DreamWaQ's form (False) samples v like z and lets the
            reconstruction's gradient reach it.
    """

    def __init__(
        self,
        history_dim: int,
        obs_dim: int,
        latent_dim: int = 16,
        encoder_dims: tuple[int, ...] = (128, 64),
        decoder_dims: tuple[int, ...] = (64, 128),
        beta: float = 1.0,
        activation: str = "elu",
        detach_velocity: bool = False,
    ):
        super().__init__()
        self.latent_dim = latent_dim
        self.beta = beta
        self.detach_velocity = detach_velocity
        code = 3 + latent_dim
        self.encoder = MLP(history_dim, 2 * code, list(encoder_dims), activation)
        self.decoder = MLP(code, obs_dim, list(decoder_dims), activation)

    def encode(self, history: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
        mu, logvar = self.encoder(history).chunk(2, dim=-1)
        return mu, logvar.clamp(-10.0, 10.0)

    def forward(self, history: torch.Tensor) -> torch.Tensor:
        """Deterministic code [v_hat, z] = mu, what the policy sees."""
        return self.encode(history)[0]

    def loss(self, history: torch.Tensor, velocity: torch.Tensor, next_obs: torch.Tensor) -> dict[str, torch.Tensor]:
        """MSE(v_hat, v) + MSE(decoder(code), o_{t+1}) + beta KL(q(z | history) || N(0, I))."""
        mu, logvar = self.encode(history)
        code = mu + torch.randn_like(mu) * torch.exp(0.5 * logvar)
        if self.detach_velocity:
            vel_loss = F.mse_loss(mu[:, :3], velocity)
            code = torch.cat([mu[:, :3].detach(), code[:, 3:]], dim=-1)
        else:
            vel_loss = F.mse_loss(code[:, :3], velocity)
        recon_loss = F.mse_loss(self.decoder(code), next_obs)
        mu_z, logvar_z = mu[:, 3:], logvar[:, 3:]
        kl = -0.5 * torch.mean(torch.sum(1.0 + logvar_z - mu_z.square() - logvar_z.exp(), dim=-1))
        total = vel_loss + recon_loss + self.beta * kl
        return {"total": total, "velocity": vel_loss, "reconstruction": recon_loss, "kl": kl}


class DreamWaQActor(MLPModel):
    """rsl-rl MLP policy whose input is [o_t, CENet(history)] instead of the raw history.

    The observation set must hold one group: the flattened history, newest observation last.
    The estimate is detached: CENet learns from its own loss (see ``AuxiliaryPPO``), not from PPO;
    its targets are the ``velocity_group`` observation and the next step's ``next_obs_group``.

    ``velocity_input``: what the policy reads as the base velocity. ``"estimate"`` (DreamWaQ): CENet's estimate.
    ``"oracle"``: the true base velocity of the ``velocity_group`` observation, an ablation with privileged input
    and an upper bound for any estimator; such a policy cannot be exported to a robot. ``"teacher"``: the true
    velocity in train mode (rollouts and PPO updates) and CENet's estimate in eval mode (play, evaluation, export),
    so the policy learns on an exact velocity and is deployed on the estimate. ``"odometry"``: the stance legs'
    odometry of the ``odometry_group`` observation (``hfplp_newton.mdp.odometry``: joint encoders, gyro and foot
    contact sensors, with the frame's sensor noise), a deployable kinematic estimate; its export takes the history
    followed by that velocity. CENet learns in every mode, and its latent z is always the policy's.
    """

    VELOCITY_INPUTS = ("estimate", "oracle", "teacher", "odometry")

    def __init__(
        self,
        obs: TensorDict,
        obs_groups: dict[str, list[str]],
        obs_set: str,
        output_dim: int,
        history_length: int = 5,
        latent_dim: int = 16,
        encoder_dims: tuple[int, ...] | list[int] = (128, 64),
        decoder_dims: tuple[int, ...] | list[int] = (64, 128),
        beta: float = 1.0,
        detach_velocity: bool = False,
        velocity_input: str = "estimate",
        velocity_group: str = "estimator",
        next_obs_group: str = "proprio",
        odometry_group: str = "odometry",
        **kwargs,
    ):
        if velocity_input not in self.VELOCITY_INPUTS:
            raise ValueError(f"velocity_input must be one of {self.VELOCITY_INPUTS}, got {velocity_input!r}")
        self.velocity_input = velocity_input
        history_dim = sum(obs[g].shape[-1] for g in obs_groups[obs_set])
        if history_dim % history_length != 0:
            raise ValueError(f"history size {history_dim} is not a multiple of history_length {history_length}")
        self.history_length = history_length
        self.frame_dim = history_dim // history_length
        self.code_dim = 3 + latent_dim
        self.velocity_group = velocity_group
        self.next_obs_group = next_obs_group
        self.odometry_group = odometry_group
        super().__init__(obs, obs_groups, obs_set, output_dim, **kwargs)
        self.estimator = CENet(
            history_dim, self.frame_dim, latent_dim, tuple(encoder_dims), tuple(decoder_dims), beta,
            detach_velocity=detach_velocity,
        )

    def _get_latent_dim(self) -> int:
        return self.frame_dim + self.code_dim

    def history(self, obs: TensorDict) -> torch.Tensor:
        return torch.cat([obs[g] for g in self.obs_groups], dim=-1)

    def get_latent(self, obs: TensorDict, masks=None, hidden_state=None) -> torch.Tensor:
        history = self.obs_normalizer(self.history(obs))
        with torch.no_grad():
            code = self.estimator(history)
        if self.velocity_input == "oracle" or (self.velocity_input == "teacher" and self.training):
            code = torch.cat([obs[self.velocity_group], code[:, 3:]], dim=-1)
        elif self.velocity_input == "odometry":
            code = torch.cat([obs[self.odometry_group], code[:, 3:]], dim=-1)
        return torch.cat([history[:, -self.frame_dim :], code], dim=-1)

    # auxiliary learning (see hfplp_newton.rl.ppo.AuxiliaryPPO)
    def auxiliary_module(self) -> nn.Module:
        return self.estimator

    def auxiliary_dataset(self, storage) -> tuple[torch.Tensor, ...]:
        """(history, velocity, o_{t+1}) of every rollout step whose next step is in the same episode.

        The next observation of step t is the stored observation of step t + 1, so the rollout's
        last step and steps that ended an episode (the next stored observation is a new episode's)
        are dropped.
        """
        obs = storage.observations
        valid = ~storage.dones[:-1].bool().reshape(storage.dones.shape[0] - 1, -1)
        history = self.obs_normalizer(self.history(obs)) if self.obs_normalization else self.history(obs)
        return history[:-1][valid], obs[self.velocity_group][:-1][valid], obs[self.next_obs_group][1:][valid]

    def auxiliary_loss(self, history, velocity, next_obs) -> dict[str, torch.Tensor]:
        return self.estimator.loss(history, velocity, next_obs)

    def as_jit(self) -> nn.Module:
        return _DreamWaQExport(self)

    def as_onnx(self, verbose: bool) -> nn.Module:
        return _DreamWaQExport(self, onnx=True)


class _DreamWaQExport(ExportInterface, nn.Module):
    """History -> deterministic action, for TorchScript and ONNX export; with ``velocity_input="odometry"``
    [history, stance odometry (3, m/s)] (concatenated) -> action."""

    def __init__(self, model: DreamWaQActor, onnx: bool = False):
        super().__init__()
        import copy

        if model.velocity_input == "oracle":
            raise ValueError(f"a policy with velocity_input={model.velocity_input!r} reads the true base velocity, which "
                             "a robot does not sense: it cannot be exported (train with 'estimate' or 'teacher')")
        self.obs_normalizer = copy.deepcopy(model.obs_normalizer)
        self.encoder = copy.deepcopy(model.estimator.encoder)
        self.mlp = copy.deepcopy(model.mlp)
        self.deterministic_output = model.distribution.as_deterministic_output_module()
        self.frame_dim = model.frame_dim
        self.code_dim = model.code_dim
        self.history_dim = model.obs_dim
        self.velocity_dim = 3 if model.velocity_input == "odometry" else 0
        self.input_size = model.obs_dim + self.velocity_dim

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        history = self.obs_normalizer(x[:, : self.history_dim])
        code = self.encoder(history)[:, : self.code_dim]
        if self.velocity_dim > 0:
            code = torch.cat([x[:, self.history_dim :], code[:, 3:]], dim=-1)
        out = self.mlp(torch.cat([history[:, -self.frame_dim :], code], dim=-1))
        return self.deterministic_output(out)
