"""The deterministic companion of Fig. 4: each variant's episode return with its policy mean.

Fig. 4 plots the training reward, which for the fine-tuned (FT) variants includes their exploration
noise, while a DAAC variant's frozen base acts deterministically. Here every variant acts with its
policy's mean, in its own training conditions (domain randomization, terrain, the random forces at
full scale), on the same seed and the same per-env commands, for one episode length.
"""

from __future__ import annotations

import numpy as np
import torch

from .common import Experiment, pyplot, save_csv, save_figure
from .rollout import load_eval_policy

__all__ = ["EPISODES_PER_TRIAL", "PAIRED_REFERENCE", "evaluation_return", "fixed_commands", "paired_lead"]

EPISODES_PER_TRIAL = 8
"""Episodes (parallel envs) per ``--trials`` unit: 40 at the default 5 trials."""

PAIRED_REFERENCE = "HFPLP-DAAC"
"""The variant every other one is compared with episode by episode (the paper's method)."""


def paired_lead(reference: np.ndarray, other: np.ndarray) -> tuple[float, float]:
    """Mean and standard error of ``reference - other`` over episodes run on the same seed and commands.

    Pairing takes out what the episodes share (their command, their robot's draws), which dominates the spread of a
    single variant's returns; NaN for fewer than two episodes."""
    d = np.asarray(reference, dtype=float) - np.asarray(other, dtype=float)
    if d.size < 2:
        return float("nan"), float("nan")
    return float(d.mean()), float(d.std(ddof=1) / np.sqrt(d.size))


def fixed_commands(num_envs: int, ranges: tuple[list[float], list[float], list[float]], seed: int) -> torch.Tensor:
    """(envs, 3) commands drawn uniformly in the task's ranges (v_x, v_y [m/s], yaw rate [rad/s]) from ``seed``."""
    gen = torch.Generator().manual_seed(seed)
    lo = torch.tensor([r[0] for r in ranges], dtype=torch.float32)
    hi = torch.tensor([r[1] for r in ranges], dtype=torch.float32)
    return lo + (hi - lo) * torch.rand(num_envs, 3, generator=gen)


def evaluation_return(exp: Experiment) -> dict:
    """Episode return, length, falls and velocity error of every variant's deterministic policy."""
    plt = pyplot()
    n = exp.trials * EPISODES_PER_TRIAL
    overrides = [
        f"env.num_envs={n}",
        f"env.seed={exp.seed}",
        "env.disturbance.enabled=true",
        "env.disturbance.curriculum_steps=0",  # the forces at the full scale training ramps up to
        "env.commands.curriculum=false",
        "env.commands.resampling_time_s=1000.0",
    ]
    table, rows, returns = [], [], {}
    for name in exp.available():
        ev = load_eval_policy(name, exp.policies[name], exp.device, overrides)
        base = ev.base
        c = ev.cfg.env.commands
        commands = fixed_commands(n, (c.lin_vel_x, c.lin_vel_y, c.ang_vel_yaw), exp.seed).to(base.device)
        base.commands_manager.set_fixed(commands)
        steps = max(int(round(base.max_episode_length * exp.time_scale)), 1)
        episode_return = torch.zeros(n, device=base.device)
        length = torch.zeros(n, device=base.device)
        vel_error = torch.zeros(n, device=base.device)
        alive = torch.ones(n, dtype=torch.bool, device=base.device)
        fell = torch.zeros(n, dtype=torch.bool, device=base.device)
        obs = ev.env.reset()
        with torch.inference_mode():
            for _ in range(steps):
                obs, reward, done, extras = ev.env.step(ev.act(obs))
                done = done.bool()
                episode_return += torch.where(alive, reward, 0.0)
                going = alive & ~done  # a done env was reset inside the step: its state is the next episode's
                vel_error += torch.where(going, (commands[:, :2] - base.base_lin_vel[:, :2]).norm(dim=1), 0.0)
                length += alive.float()
                fell |= alive & done & ~extras["time_outs"].bool()
                alive &= ~done
                if not alive.any():
                    break
        ret = episode_return.cpu().numpy()
        returns[name] = ret
        err = (vel_error / length.clamp(min=1)).cpu().numpy()
        table.append({
            "variant": name,
            "episodes": n,
            "return": round(float(ret.mean()), 3),
            "return_episode_std": round(float(ret.std()), 3),
            "episode_length_s": round(float(length.mean()) * base.dt, 2),
            "fall_rate": round(float(fell.float().mean()), 3),
            "vel_error_mps": round(float(err.mean()), 3),
        })
        rows += [{"variant": name, "episode": i, "command_x": float(commands[i, 0]), "command_y": float(commands[i, 1]),
                  "command_yaw": float(commands[i, 2]), "return": float(ret[i]), "length_s": float(length[i]) * base.dt,
                  "fell": bool(fell[i]), "vel_error_mps": float(err[i])} for i in range(n)]
    if PAIRED_REFERENCE in returns:  # the reference's lead over each variant, episode by episode
        key = PAIRED_REFERENCE.lower().replace("-", "_")
        for row in table:
            lead, se = paired_lead(returns[PAIRED_REFERENCE], returns[row["variant"]])  # 0 and 0 on its own row
            row[f"{key}_lead"], row[f"{key}_lead_se"] = round(lead, 3), round(se, 3)
    fig, ax = plt.subplots(figsize=(7, 3.5))
    ax.bar(np.arange(len(table)), [r["return"] for r in table], yerr=[r["return_episode_std"] for r in table],
           capsize=4)
    ax.set_xticks(np.arange(len(table)), [r["variant"] for r in table], rotation=15)
    ax.set_ylabel("episode return, policy mean")
    ax.set_title("Deterministic evaluation return (same seed and commands; Fig. 4's companion)")
    return {"title": "Deterministic evaluation return beside Fig. 4", "table": table,
            "figures": [save_figure(fig, exp.path("evaluation_return.png"))],
            "csv": [save_csv(exp.path("evaluation_return.csv"), rows)]}
