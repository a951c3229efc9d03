"""Re-express a trained policy for a fine-tune that changes its parameterization, acting the same.

Four changes are supported: another feed-forward torque scale (:func:`rescale_feedforward`), a
longer observation history for the actor (:func:`extend_history`), the stance legs' odometry as a further actor
input (:func:`add_odometry_input`) and another critic observation (:func:`remap_critic_inputs`). One change acts
differently on purpose: :func:`add_speed_feedback` closes a proportional loop on the base speed through that odometry
input, exact in the first layer, acting as before wherever the odometry reads the command.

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
import json
import math
import re

import torch

from ..config import ConfigError, TaskCfg
from ..deploy import ODOMETRY_ACTOR_GROUPS

__all__ = [
    "PD_FRACTION_MODEL",
    "SPEED_FEEDBACK_AXES",
    "adapt_for_fine_tune",
    "add_odometry_input",
    "add_speed_feedback",
    "critic_input_layout",
    "extend_history",
    "last_action_columns",
    "policy_step_layout",
    "reexpress_pd_fraction",
    "remap_critic_inputs",
    "rescale_feedforward",
]

PD_FRACTION_MODEL = "hfplp_newton.rl.models:PDFractionMLPModel"
"""``train.actor.class_name`` of an actor re-expressed by :func:`reexpress_pd_fraction`."""

SPEED_FEEDBACK_AXES = {"xy": (0, 1), "x": (0,), "y": (1,)}
"""``train.speed_feedback_axes``: the planar command components (0: v_x, 1: v_y) that :func:`add_speed_feedback`'s loop
corrects."""


def _with_networks(checkpoint: dict, **networks: dict) -> dict:
    """``checkpoint`` with the given ``<name>_state_dict`` entries replaced and its optimizer state dropped
    (the optimizer's moments belong to the old parameterization)."""
    kept = {k: v for k, v in checkpoint.items() if k != "optimizer_state_dict" and k not in networks}
    return {**kept, **networks}


def _observation_layouts(cfg: TaskCfg) -> tuple[list[tuple[str, int, int]], list[tuple[str, int, int]]]:
    """(term, first column, width) of one step of the ``"policy"`` group and of the ``"privileged"``
    group, read from a one-env probe of ``cfg``'s env on a plane: on the GPU where there is one (a GPU machine
    may have no CPU compiler for Warp: the device bundle ships Warp without its LLVM), else on the CPU."""
    from ..device import resolve_device
    from ..env import LocomotionEnv

    probe = copy.deepcopy(cfg.env)
    probe.num_envs, probe.terrain.kind, probe.disturbance.enabled = 1, "plane", False
    probe.sim.capture_env_step = False  # CUDA only; the layout is the same without it
    env = LocomotionEnv(probe, resolve_device("auto"))
    return env.observation_layout("policy"), env.observation_layout("privileged")


def policy_step_layout(cfg: TaskCfg) -> tuple[dict[str, tuple[int, int]], int]:
    """``({term: (first column, width)}, width)`` of one step of the ``"policy"`` observation (the actor's history
    holds ``history_length`` such steps, oldest first)."""
    step = _observation_layouts(cfg)[0]
    return {name: (start, width) for name, start, width in step}, sum(width for _, _, width in step)


def critic_input_layout(cfg: TaskCfg) -> list[tuple[str, int, int]]:
    """(term, first column, width) of the ``"critic"`` observation: one noise-free step of the policy
    terms, then the privileged terms (named ``privileged/<term>``, a term may sit in both groups)."""
    step, privileged = _observation_layouts(cfg)
    offset = sum(width for _, _, width in step)
    return step + [(f"privileged/{name}", offset + start, width) for name, start, width in privileged]


def last_action_columns(cfg: TaskCfg, num_joints: int) -> dict[str, list[int]]:
    """Input columns of the ``"policy"`` observation (the history) and of the ``"critic"`` one (one
    step, then the privileged terms) that hold the tau_ff half of ``last_action``; empty if unobserved."""
    layout, step = policy_step_layout(cfg)
    if "last_action" not in layout:
        return {"policy": [], "critic": []}
    start = layout["last_action"][0] + num_joints  # the q_ref half first, then tau_ff
    tau = list(range(start, start + num_joints))
    return {"policy": [h * step + c for h in range(cfg.env.observations.history_length) for c in tau], "critic": tau}


def _history_actor(trained: TaskCfg, checkpoint: dict, source: str, change: str) -> dict[str, torch.Tensor]:
    """A copy of ``checkpoint``'s actor state, whose first layer must read the history alone (HFPLP's MLP over the
    ``"policy"`` observation) for a re-wiring that ``change`` names; raises ``ConfigError`` naming ``source`` otherwise."""
    groups = trained.train.obs_groups.get("actor")
    if groups != ["policy"]:
        raise ConfigError(f"{source}: its actor reads {groups}, not ['policy']: only an actor that reads the history "
                          f"alone can be {change}")
    actor = {k: v.clone() for k, v in checkpoint["actor_state_dict"].items()}
    if any(k.startswith("estimator.") for k in actor):
        raise ConfigError(f"{source}: its actor reads the history through an estimator (DreamWaQ's CENet); only an "
                          f"actor whose first layer reads the whole history (HFPLP's) can be {change}")
    return actor


def extend_history(trained: TaskCfg, history_length: int, checkpoint: dict, source: str = "checkpoint") -> dict:
    """``checkpoint``'s actor (trained as ``trained``) re-wired to read ``history_length`` steps of o_t.

    The actor's input holds the history oldest first: the newest ``trained`` steps keep their
    weights and the older ones enter with zero weights, so the policy starts acting as it was
    trained and fine-tuning may teach it to use the longer past. The critic is untouched.

    Returns:
        A new checkpoint dict with the re-wired actor and without optimizer state.
    """
    old = trained.env.observations.history_length
    actor = _history_actor(trained, checkpoint, source, "given a longer one")
    if history_length < old:
        raise ConfigError(f"env.observations.history_length {history_length} is shorter than the {old} steps {source} "
                          "was trained with: a history can only grow in a fine-tune")
    weight = actor["mlp.0.weight"]
    if weight.shape[1] % old:
        raise ConfigError(f"{source}: its actor reads {weight.shape[1]} inputs, not a whole number of {old} history steps")
    step = weight.shape[1] // old
    actor["mlp.0.weight"] = torch.cat([weight.new_zeros(weight.shape[0], (history_length - old) * step), weight], dim=1)
    return _with_networks(checkpoint, actor_state_dict=actor)


def add_odometry_input(trained: TaskCfg, checkpoint: dict, source: str = "checkpoint") -> dict:
    """``checkpoint``'s actor (trained as ``trained``, reading the history alone) re-wired to read
    :data:`ODOMETRY_ACTOR_GROUPS`: the history, then the stance legs' odometry.

    The three velocity inputs enter with zero weights after the history's columns, so the policy starts acting as it
    was trained, and fine-tuning may teach it to use the velocity (the walk's speed follows the joint damping it
    meets while it sees no velocity: docs/training.md, 2026-12-25, CPU). The critic is untouched.

    Returns:
        A new checkpoint dict with the re-wired actor and without optimizer state.
    """
    actor = _history_actor(trained, checkpoint, source, "given the odometry after it (DreamWaQ's takes it as "
                           "train.actor.velocity_input=odometry)")
    weight = actor["mlp.0.weight"]
    actor["mlp.0.weight"] = torch.cat([weight, weight.new_zeros(weight.shape[0], 3)], dim=1)
    return _with_networks(checkpoint, actor_state_dict=actor)


def add_speed_feedback(cfg: TaskCfg, checkpoint: dict, gain: float, source: str = "checkpoint",
                       axes: str = "xy") -> dict:
    """``checkpoint``'s actor (trained as ``cfg``, reading :data:`ODOMETRY_ACTOR_GROUPS`) re-wired to act, wherever it
    reads the velocity command c, as the same actor does on c + ``gain`` (c - v) in the planar components ``axes``
    (:data:`SPEED_FEEDBACK_AXES`: v_x and v_y, or one of them), v being the stance legs' odometry [m/s, base frame]: a
    proportional loop on the base speed around the trained policy.

    Its first layer is linear in both inputs, so this is exact: each history frame's v_x and v_y command columns are
    scaled by 1 + gain, and the odometry's v_x and v_y columns get -gain times their sum (in the command's observation
    scale) added to what training gave them. Where the odometry reads the command (v = c) the policy acts as before.
    The yaw-rate command, which the odometry does not measure, and the critic are untouched.

    Returns:
        A new checkpoint dict with the re-wired actor and without optimizer state.
    """
    groups = cfg.train.obs_groups.get("actor")
    if groups != ODOMETRY_ACTOR_GROUPS:
        raise ConfigError(f"{source}: its actor reads {groups}, not {ODOMETRY_ACTOR_GROUPS}: a speed loop needs the "
                          "odometry input (add_odometry_input)")
    if not math.isfinite(gain) or gain < 0:
        raise ConfigError(f"speed feedback gain must be a finite number >= 0, got {gain}")
    if axes not in SPEED_FEEDBACK_AXES:
        raise ConfigError(f"speed feedback axes must be one of {list(SPEED_FEEDBACK_AXES)}, got {axes!r}")
    actor = {k: v.clone() for k, v in checkpoint["actor_state_dict"].items()}
    (layout, step), history = policy_step_layout(cfg), cfg.env.observations.history_length
    weight = actor["mlp.0.weight"]
    if weight.shape[1] != history * step + 3:
        raise ConfigError(f"{source}: its actor reads {weight.shape[1]} inputs, not {history} history steps of {step} "
                          "and the 3 of the odometry")
    scale = cfg.env.observations.scales.get("velocity_command", 1.0)
    for axis in SPEED_FEEDBACK_AXES[axes]:  # v_x, v_y: the command's first two, the odometry's first two
        columns = [h * step + layout["velocity_command"][0] + axis for h in range(history)]
        weight[:, history * step + axis] -= gain * scale * weight[:, columns].sum(dim=1)
        weight[:, columns] *= 1.0 + gain
    return _with_networks(checkpoint, actor_state_dict=actor)


def remap_critic_inputs(trained: TaskCfg, cfg: TaskCfg, checkpoint: dict, source: str = "checkpoint") -> dict:
    """``checkpoint``'s critic (trained as ``trained``) re-wired to read ``cfg``'s critic observation.

    The columns of each term both configs observe keep their weights; a term only ``cfg`` observes
    (e.g. the randomized joint dynamics, ``env.observations.privileged``) enters with zero weights,
    so the value function starts as it was trained; a term only ``trained`` observed is dropped. The
    actor is untouched. Fine-tuning then changes one thing: what the critic may learn to use.

    Returns:
        A new checkpoint dict with the re-wired critic and without optimizer state (its moments
        belong to the old input).
    """
    if trained.train.obs_groups.get("critic") != ["critic"] or cfg.train.obs_groups.get("critic") != ["critic"]:
        raise ConfigError(f"{source}: only a critic that reads the 'critic' observation can be re-wired")
    old = {name: (start, width) for name, start, width in critic_input_layout(trained)}
    new = critic_input_layout(cfg)
    critic = {k: v.clone() for k, v in checkpoint["critic_state_dict"].items()}
    weight = critic["mlp.0.weight"]
    expected = sum(width for _, width in old.values())
    if weight.shape[1] != expected:
        raise ConfigError(f"{source}: its critic reads {weight.shape[1]} inputs, but the config it was trained with gives {expected}")
    rewired = weight.new_zeros(weight.shape[0], sum(width for _, _, width in new))
    for name, start, width in new:
        if name in old:
            if old[name][1] != width:
                raise ConfigError(f"{source}: critic input term {name!r} is {old[name][1]} wide there but {width} here")
            term = name.removeprefix("privileged/")
            # an input scaled by s there and s' here is read back at s / s'
            ratio = trained.env.observations.scales.get(term, 1.0) / cfg.env.observations.scales.get(term, 1.0)
            rewired[:, start : start + width] = weight[:, old[name][0] : old[name][0] + width] * ratio
    critic["mlp.0.weight"] = rewired
    return _with_networks(checkpoint, critic_state_dict=critic)


_READS = {"actor": "policy", "critic": "critic"}
"""The observation group each network reads, whose column layout the re-expressions rewrite."""


def _check_reads(cfg: TaskCfg, name: str, source: str) -> None:
    """Raise ``ConfigError`` unless network ``name`` reads only its group of :data:`_READS`."""
    group = _READS[name]
    if cfg.train.obs_groups.get(name) != [group]:
        raise ConfigError(f"{source}: the {name} reads {cfg.train.obs_groups.get(name)}, not [{group!r}]")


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
        _check_reads(cfg, name, source)
        columns = observed[group]
        if columns and max(columns) >= state["mlp.0.weight"].shape[1]:
            raise ConfigError(f"{source}: the {name}'s input ({state['mlp.0.weight'].shape[1]}) does not hold the last actions")
        state["mlp.0.weight"][:, columns] *= 1.0 / r
    return _with_networks(checkpoint, actor_state_dict=actor, critic_state_dict=critic)


def _pd_fraction_maps(cfg: TaskCfg, alpha: float, n: int) -> tuple[torch.Tensor, torch.Tensor]:
    """(M, S) of the re-expressed action ``a' = M a + S j``, with ``j`` the newest frame's joint_pos observation.

    With q_ref = q0 + s_q a_q, tau_ff = offset + s_t a_tau and j = k (q - q0), the re-expression q_ref' = q + alpha e,
    tau_ff' = tau_ff + Kp0 (1 - alpha) e (e = q_ref - q, :func:`hfplp_newton.deploy.reexpress_targets`) reads, in
    action units: a_q' = alpha a_q + (1 - alpha) j / (s_q k), a_tau' = a_tau + Kp0 (1 - alpha) (s_q a_q - j / k) / s_t.
    """
    act, k = cfg.env.actuator, cfg.env.observations.scales.get("joint_pos", 1.0)
    kp0 = torch.as_tensor(act.kp, dtype=torch.float32).expand(n)
    eye = torch.eye(n)
    m = torch.zeros(2 * n, 2 * n)
    m[:n, :n] = alpha * eye
    m[n:, :n] = torch.diag(kp0 * (1.0 - alpha) * act.position_scale / act.torque_scale)
    m[n:, n:] = eye
    skip = torch.cat([eye * (1.0 - alpha) / (act.position_scale * k), -torch.diag(kp0 * (1.0 - alpha) / (act.torque_scale * k))])
    return m, skip


def reexpress_pd_fraction(cfg: TaskCfg, checkpoint: dict, alpha: float, source: str = "checkpoint") -> dict:
    """``checkpoint``'s HFPLP policy re-expressed to leave ``alpha`` of its PD error, for a :data:`PD_FRACTION_MODEL`.

    The hybrid actuator reads q_ref and tau_ff only through ``Kp q_ref + tau_ff``, so at the trained gain Kp0 the
    action (q_t + alpha e, tau_ff + Kp0 (1 - alpha) e) makes every substep's torque the same as (q_ref, tau_ff), with
    alpha of the PD error left (``hfplp-sim2sim --pd-fraction``, ``docs/sim2sim.md`` 2026-12-22). Here that is the
    network's own output: its last layer gives M a and a fixed skip adds S j from the newest joint positions
    (:class:`~hfplp_newton.rl.models.SkipMLP`), and the actor's first layer reads each observed last action a' back as
    the a it stands for, with the joint positions of the frame it was decided on. So the actor must not read its oldest
    frame (a history extended by one, :func:`extend_history`, first). Then, once a fresh episode's history is full,
    it acts exactly as the re-expressed policy. The critic, with one step, reads its last action back with that step's
    own positions (inexact; it is the fine-tune's to learn). The action std follows the same map (its tau_ff part as
    the root of the summed variances).

    Returns:
        A new checkpoint dict without optimizer state.
    """
    if cfg.env.actuator.mode != "hybrid" or cfg.daac.base_checkpoint:
        raise ConfigError(f"{source}: only a hybrid (HFPLP) stage-1 policy can be re-expressed with a PD fraction")
    if not 0.0 < alpha <= 1.0:
        raise ConfigError(f"train.actor.pd_fraction must be in (0, 1], got {alpha}")
    actor = {k: v.clone() for k, v in checkpoint["actor_state_dict"].items()}
    networks = {"actor": actor}
    if "critic_state_dict" in checkpoint:  # an actor-only slim checkpoint has none (its fine-tune warms a new one up)
        networks["critic"] = {k: v.clone() for k, v in checkpoint["critic_state_dict"].items()}
    for name in networks:
        _check_reads(cfg, name, source)
    out = _last_linear(actor)
    n = actor[f"{out}.weight"].shape[0] // 2
    m, skip = _pd_fraction_maps(cfg, alpha, n)
    m_inv = torch.linalg.inv(m)
    actor[f"{out}.weight"] = m @ actor[f"{out}.weight"]
    actor[f"{out}.bias"] = m @ actor[f"{out}.bias"]
    if "distribution.std_param" not in actor:
        raise ConfigError(f"{source}: the actor has no std_param (std_type 'scalar') to re-express")
    std = actor["distribution.std_param"]
    actor["distribution.std_param"] = torch.sqrt((m**2) @ std**2)
    layout, step = policy_step_layout(cfg)
    if "last_action" not in layout or "joint_pos" not in layout:
        raise ConfigError(f"{source}: its observation lacks last_action or joint_pos, which the re-expression reads")
    k_la = cfg.env.observations.scales.get("last_action", 1.0)
    la = torch.arange(layout["last_action"][0], layout["last_action"][0] + 2 * n)
    jp = torch.arange(layout["joint_pos"][0], layout["joint_pos"][0] + n)
    history = cfg.env.observations.history_length
    if actor["mlp.0.weight"][:, :step].abs().max() > 0:
        raise ConfigError(
            f"{source}: the actor reads its oldest history frame, whose last action was decided on a frame the history "
            f"no longer holds; extend the history by one for an exact re-expression (env.observations.history_length="
            f"{history + 1})")
    skip_weight = torch.zeros(2 * n, actor["mlp.0.weight"].shape[1])
    skip_weight[:, (history - 1) * step + jp] = skip  # the newest frame, last in the history
    actor["mlp.skip_weight"] = skip_weight
    # frame f holds the action decided on frame f - 1 (the oldest frame is unread); the critic's one step: on itself
    frames = {"actor": [(f * step, (f - 1) * step) for f in range(1, history)], "critic": [(0, 0)]}
    for name, state in networks.items():
        w = state["mlp.0.weight"]
        new = w.clone()
        for at, decided_on in frames[name]:
            w_la = w[:, at + la]
            new[:, at + la] = w_la @ m_inv
            new[:, decided_on + jp] -= k_la * (w_la @ m_inv @ skip)
        state["mlp.0.weight"] = new
    return _with_networks(checkpoint, **{f"{name}_state_dict": state for name, state in networks.items()})


def adapt_for_fine_tune(trained: TaskCfg, cfg: TaskCfg, checkpoint: dict, source: str = "checkpoint") -> tuple[dict, list[str]]:
    """``checkpoint`` (trained as ``trained``) re-expressed for a fine-tune as ``cfg``, acting the same.

    Applies what differs of: the tau_ff scale (:func:`rescale_feedforward`), the split of the PD error
    (``env.actuator.pd_fraction``, which needs no new weights), the history length
    (:func:`extend_history`), the actor's odometry input (:func:`add_odometry_input`), a speed loop through it
    (:func:`add_speed_feedback`, which acts differently on purpose) and the critic's privileged terms
    (:func:`remap_critic_inputs`), and
    updates ``trained`` in place to match, so that a compatibility check then compares the rest.

    Returns:
        The checkpoint (``checkpoint`` itself when nothing differs) and one line per change made.
    """
    changes = []
    mine, theirs = cfg.env.actuator, trained.env.actuator
    if mine.mode == theirs.mode == "hybrid" and mine.torque_scale != theirs.torque_scale:
        checkpoint = rescale_feedforward(trained, checkpoint, mine.torque_scale, source)
        changes.append(f"rescaled from tau_ff = {theirs.torque_scale:g} N·m x a to {mine.torque_scale:g} N·m x a (the same policy)")
        theirs.torque_scale = mine.torque_scale
    if mine.mode == theirs.mode == "hybrid" and mine.pd_fraction != theirs.pd_fraction:
        # no weight changes: the split re-expresses the motors' targets at the observed joints, so every torque at the
        # trained Kp is the plain law's (env.actuator.pd_fraction); the closing phase of stage 1 starts so
        changes.append(f"the motors get {mine.pd_fraction:g} of the policy's PD error instead of {theirs.pd_fraction:g}, "
                       f"the rest as tau_ff (the same torques at Kp {theirs.kp:g})")
        theirs.pd_fraction = mine.pd_fraction
    ours, old = cfg.env.observations.history_length, trained.env.observations.history_length
    if ours != old:
        checkpoint = extend_history(trained, ours, checkpoint, source)
        changes.append(f"extended the actor from {old} to {ours} history steps (the older ones at zero weight)")
        trained.env.observations.history_length = ours
    if cfg.env.observations.privileged != trained.env.observations.privileged:
        checkpoint = remap_critic_inputs(trained, cfg, checkpoint, source)
        changes.append(f"re-wired the critic from privileged {trained.env.observations.privileged} to "
                       f"{cfg.env.observations.privileged} (new terms at zero weight)")
        trained.env.observations.privileged = list(cfg.env.observations.privileged)
    if cfg.train.obs_groups.get("actor") == ODOMETRY_ACTOR_GROUPS and trained.train.obs_groups.get("actor") == ["policy"]:
        checkpoint = add_odometry_input(trained, checkpoint, source)  # after the history's extension
        changes.append("gave the actor the stance legs' odometry after its history (at zero weight)")
        trained.train.obs_groups["actor"] = list(ODOMETRY_ACTOR_GROUPS)
    mine_groups, their_groups = cfg.train.obs_groups.get("actor"), trained.train.obs_groups.get("actor")
    if mine_groups != their_groups:
        raise ConfigError(f"{source}: its actor reads {their_groups}, this run's {mine_groups}; a fine-tune can add the "
                          f"odometry input, not take one away: pass --set 'train.obs_groups.actor={json.dumps(their_groups)}'")
    gain, trained_gain = cfg.train.speed_feedback_gain, trained.train.speed_feedback_gain
    axes, trained_axes = cfg.train.speed_feedback_axes, trained.train.speed_feedback_axes
    if gain != trained_gain or (gain and axes != trained_axes):
        if trained_gain:
            raise ConfigError(f"{source} carries a speed loop of gain {trained_gain:g} on {trained_axes} in its weights; "
                              f"a fine-tune adds one only to a policy without (train.speed_feedback_gain="
                              f"{trained_gain:g} and train.speed_feedback_axes={trained_axes!r} keep it)")
        checkpoint = add_speed_feedback(trained, checkpoint, gain, source, axes)  # after the odometry input
        changes.append(f"closed a speed loop of gain {gain:g} on {axes} through the odometry input (the command "
                       "corrected by the speed error)")
        trained.train.speed_feedback_gain, trained.train.speed_feedback_axes = gain, axes
    if cfg.train.actor.get("class_name") == PD_FRACTION_MODEL and trained.train.actor.get("class_name") != PD_FRACTION_MODEL:
        alpha = float(cfg.train.actor.get("pd_fraction", 1.0))
        checkpoint = reexpress_pd_fraction(trained, checkpoint, alpha, source)  # after the history's extension
        changes.append(f"re-expressed to leave {alpha:g} of its PD error (the same torques at Kp {trained.env.actuator.kp})")
        trained.train.actor = dict(cfg.train.actor)
    return checkpoint, changes
