"""Re-express a trained HFPLP policy under another feed-forward torque scale, acting the same.

HFPLP's actions map to ``tau_ff = offset + torque_scale * a_tau`` (:class:`~hfplp_newton.actuator.HybridActuator`).
A policy trained at scale ``s`` is the same policy at scale ``s'`` when its tau_ff outputs (mean and
std) are multiplied by ``r = s / s'`` and every input that observes the last tau_ff action
(``last_action``, in each history slot of the actor and in the critic) is read back divided by ``r``.
Fine-tuning the rescaled policy then starts from identical behaviour and changes one thing: how far a
PPO step, the exploration noise and the action-based reward terms reach in N·m (issue "HFPLP as the
paper defines it": a tau_ff scale that can hold the stance). ``hfplp-train --fine-tune CKPT --set
env.actuator.torque_scale=S`` rescales a checkpoint trained at another scale this way.
"""

from __future__ import annotations

import copy
import re

import torch

from ..config import ConfigError, TaskCfg

__all__ = ["last_action_columns", "rescale_feedforward"]


def last_action_columns(cfg: TaskCfg, num_joints: int) -> dict[str, list[int]]:
    """Input columns of the ``"policy"`` observation (the history) and of the ``"critic"`` one (one
    step, then the privileged terms) that hold the tau_ff half of ``last_action``; empty if unobserved."""
    from ..env import LocomotionEnv

    probe = copy.deepcopy(cfg.env)
    probe.num_envs, probe.terrain.kind, probe.disturbance.enabled = 1, "plane", False
    probe.sim.capture_env_step = False  # CUDA only; the layout is the same without it
    env = LocomotionEnv(probe, "cpu")
    layout = {name: (start, width) for name, start, width in env.observation_layout("policy")}
    if "last_action" not in layout:
        return {"policy": [], "critic": []}
    start = layout["last_action"][0] + num_joints  # the q_ref half first, then tau_ff
    tau = list(range(start, start + num_joints))
    step = sum(width for _, width in layout.values())
    return {"policy": [h * step + c for h in range(cfg.env.observations.history_length) for c in tau], "critic": tau}


def _last_linear(state: dict[str, torch.Tensor]) -> str:
    layers = [k[: -len(".weight")] for k in state if re.fullmatch(r"mlp\.\d+\.weight", k)]
    return max(layers, key=lambda k: int(k.split(".")[1]))


def rescale_feedforward(cfg: TaskCfg, checkpoint: dict, torque_scale: float, source: str = "checkpoint") -> dict:
    """``checkpoint``'s policy (trained as ``cfg``) re-expressed at ``torque_scale``, acting the same.

    Args:
        cfg: the resolved config the checkpoint was trained with (hybrid actions, not DAAC).
        checkpoint: the loaded checkpoint (``actor_state_dict``, ``critic_state_dict``, ...).
        torque_scale: the new tau_ff scale [N·m per action unit], > 0.
        source: how the user named the checkpoint, for error messages.

    Returns:
        A new checkpoint dict with the rescaled actor and critic and without optimizer state (its
        moments belong to the old parameterization).
    """
    if cfg.env.actuator.mode != "hybrid":
        raise ConfigError(f"{source} has env.actuator.mode {cfg.env.actuator.mode!r}: only hybrid (HFPLP) policies have a tau_ff scale")
    if not torque_scale > 0.0:
        raise ConfigError(f"env.actuator.torque_scale must be positive to rescale {source}, got {torque_scale}")
    if cfg.daac.base_checkpoint:
        raise ConfigError(f"{source} is a DAAC policy; rescale its stage-1 base instead")
    unknown = sorted(k for k in checkpoint if k.endswith("_state_dict") and k not in ("actor_state_dict", "critic_state_dict", "optimizer_state_dict"))
    if unknown:
        raise ConfigError(f"{source} holds {unknown}: only actor and critic networks can be rescaled")
    actor = {k: v.clone() for k, v in checkpoint["actor_state_dict"].items()}
    critic = {k: v.clone() for k, v in checkpoint["critic_state_dict"].items()}
    r = cfg.env.actuator.torque_scale / torque_scale
    out = _last_linear(actor)
    n = actor[f"{out}.weight"].shape[0] // 2
    tau = slice(n, 2 * n)
    actor[f"{out}.weight"][tau] *= r
    actor[f"{out}.bias"][tau] *= r
    if "distribution.std_param" in actor:
        actor["distribution.std_param"][tau] *= r
    elif "distribution.log_std_param" in actor:
        actor["distribution.log_std_param"][tau] += torch.log(torch.tensor(r))
    else:
        raise ConfigError(f"{source}: the actor has no std parameter to rescale")
    # the rescaled actions are observed back as r * a: the first layer reads them as before
    observed = last_action_columns(cfg, n)
    for name, state, group in (("actor", actor, "policy"), ("critic", critic, "critic")):
        if cfg.train.obs_groups.get(name) != [group]:
            raise ConfigError(f"{source}: the {name} reads {cfg.train.obs_groups.get(name)}, not [{group!r}]")
        columns = observed[group]
        if columns and max(columns) >= state["mlp.0.weight"].shape[1]:
            raise ConfigError(f"{source}: the {name}'s input ({state['mlp.0.weight'].shape[1]}) does not hold the last actions")
        state["mlp.0.weight"][:, columns] *= 1.0 / r
    kept = {k: v for k, v in checkpoint.items() if not k.endswith("_state_dict")}
    return {**kept, "actor_state_dict": actor, "critic_state_dict": critic}
