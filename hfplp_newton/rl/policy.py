"""Load trained policies back: the run's resolved config, an env for it, and the inference policy."""

from __future__ import annotations

import json
import os

from ..config import TaskCfg, config_from_dict, deep_update, parse_override
from .runner import find_checkpoint, make_runner

__all__ = ["load_policy", "load_run_config", "resolve_base_checkpoint"]


def resolve_base_checkpoint(cfg: TaskCfg, run_dir: str) -> None:
    """Make a DAAC run's ``daac.base_checkpoint`` absolute: a relative path names a file in ``run_dir``."""
    base = cfg.daac.base_checkpoint
    if base and not os.path.isabs(base):
        cfg.daac.base_checkpoint = os.path.join(os.path.abspath(run_dir), base)


def load_run_config(checkpoint: str, overrides: list[str] | None = None, device: str | None = None) -> tuple[TaskCfg, str]:
    """The resolved config saved beside ``checkpoint`` (a file or run directory), with overrides applied.

    A run trained with the CUDA-only env-step graph (``env.sim.capture_env_step``) is played elsewhere
    without it when ``device`` is not CUDA, unless an override sets it (a note says so).

    Returns:
        The config and the checkpoint file path.

    Raises:
        FileNotFoundError: If the checkpoint or the run's ``config.json`` is missing.
    """
    ckpt = find_checkpoint(checkpoint)
    path = os.path.join(os.path.dirname(os.path.abspath(ckpt)), "config.json")
    if not os.path.isfile(path):
        raise FileNotFoundError(f"{path!r} (the run's resolved config) is missing beside checkpoint {ckpt!r}")
    with open(path) as f:
        data = json.load(f)
    user: dict = {}
    for text in overrides or []:
        user = deep_update(user, parse_override(text))
    cfg = config_from_dict(deep_update(data, user))
    resolve_base_checkpoint(cfg, os.path.dirname(path))
    set_by_user = "capture_env_step" in user.get("env", {}).get("sim", {})  # in any override form
    if device is not None and not device.startswith("cuda") and cfg.env.sim.capture_env_step and not set_by_user:
        # a speed setting of the machine it trained on, not part of the task
        cfg.env.sim.capture_env_step = False
        print(f"[hfplp] note: {ckpt} trained with env.sim.capture_env_step (CUDA only); off on {device}", flush=True)
    return cfg, ckpt


def load_policy(cfg: TaskCfg, checkpoint: str, env, device: str):
    """The deterministic policy of ``checkpoint`` for ``env``; returns ``(policy, runner)``."""
    runner = make_runner(cfg, env, device, verbose=False)
    runner.load(checkpoint, load_cfg={"actor": True}, map_location=device)
    return runner.get_inference_policy(device=device), runner
