"""Build the environment a task trains in: stage 1 directly, stage 2 around a frozen base policy."""

from __future__ import annotations

from .config import ConfigError, TaskCfg
from .env import LocomotionEnv

__all__ = ["check_base_compatible", "make_env"]


def check_base_compatible(cfg: TaskCfg, base: TaskCfg, source: str = "daac.base_checkpoint", fine_tune: bool = False) -> None:
    """The env must present a trained policy (a DAAC base, or one to fine-tune) the observations and actions it learned.

    Args:
        cfg: the task about to run.
        base: the resolved config the policy was trained with.
        source: how the user named the policy, for the error message.
        fine_tune: the policy is to be fine-tuned (the hint names the ``--set`` that matches), not a DAAC base.
    """
    pairs = {
        "env.actuator.mode": (cfg.env.actuator.mode, base.env.actuator.mode),
        "env.observations.policy": (cfg.env.observations.policy, base.env.observations.policy),
        "env.observations.history_length": (cfg.env.observations.history_length, base.env.observations.history_length),
        # the actor reads only its own terms' scales: the critic's privileged ones may differ
        "env.observations.scales": tuple(
            {k: v for k, v in c.env.observations.scales.items() if k in base.env.observations.policy} for c in (cfg, base)
        ),
        "env.actuator.position_scale": (cfg.env.actuator.position_scale, base.env.actuator.position_scale),
    }
    if base.env.actuator.mode == "hybrid":  # position actions carry no tau_ff, so no torque scale or zero to agree on
        pairs["env.actuator.torque_scale"] = (cfg.env.actuator.torque_scale, base.env.actuator.torque_scale)
        pairs["env.actuator.feedforward_offset"] = (cfg.env.actuator.feedforward_offset, base.env.actuator.feedforward_offset)
        # the split of its PD error the motors got: without it the same actions carry another joint_tracking charge,
        # and another torque wherever the joints' Kp is not the trained one
        pairs["env.actuator.pd_fraction"] = (cfg.env.actuator.pd_fraction, base.env.actuator.pd_fraction)
    for key, (mine, theirs) in pairs.items():
        if mine != theirs:
            daac_task = "use the DAAC task made for that base (hfplp_daac for HFPLP, dreamwaq_daac for DreamWaQ)"
            if fine_tune:
                hint = f"pass --set {key}={theirs!r} or fine-tune with the task it was trained as ({base.name})"
            elif key == "env.actuator.mode":
                hint = daac_task
            else:  # the right family, another setting: the base's own value makes the env act as it learned
                hint = f"pass --set {key}={theirs!r} or {daac_task}"
            raise ConfigError(f"{source} was trained with {key} = {theirs!r} but this task has {mine!r}; {hint}")


def make_env(cfg: TaskCfg, device: str):
    """A :class:`LocomotionEnv`, wrapped in a :class:`CompensationEnv` when ``cfg.daac`` names a base."""
    env = LocomotionEnv(cfg.env, device)
    if not cfg.daac.base_checkpoint:
        return env
    from .compensation import CompensationEnv
    from .rl.policy import load_policy, load_run_config

    base_cfg, ckpt = load_run_config(cfg.daac.base_checkpoint)
    check_base_compatible(cfg, base_cfg)
    policy, _ = load_policy(base_cfg, ckpt, env, device)
    return CompensationEnv(env, policy, cfg.daac.torque_scale)
