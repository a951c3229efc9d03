"""How much an HFPLP actor that reads the stance odometry after its history (``train.obs_groups.actor=["policy",
"odometry"]``) weighs that input, from its first layer: the mean absolute weight of the three odometry columns
against the history's, and per m/s the column norm of the odometry's v_x against the velocity command's v_x summed
over the history's frames (both as the layer sees them, after the observation scale). A fine-tune gives these
columns zero weights (``reparam.add_odometry_input``), so the figures say how far training moved them
(docs/training.md, 2026-12-25).

Usage: python tools/experiments/odometry_weights.py [--csv OUT_CSV] CHECKPOINT [CHECKPOINT ...]
       (CHECKPOINT: a run folder, its newest checkpoint, or a checkpoint file with config.json beside it)
"""

from __future__ import annotations

import argparse
import sys

import torch

__all__ = ["input_weights", "main"]


def input_weights(weight: torch.Tensor, history_length: int, command_column: int, command_scale: float) -> dict:
    """The odometry's share of ``weight`` (the first layer, ``[hidden, history_length * step + 3]``, the odometry's
    three columns last): ``odometry_mean_abs``, ``history_mean_abs``, their ratio ``odometry_share``, and per m/s
    ``vx_norm_ratio``, the odometry's v_x column norm over the command's v_x (column ``command_column`` of each
    history step, scaled by ``command_scale``) summed over the steps."""
    inputs = weight.shape[1] - 3
    if history_length < 1 or inputs % history_length:
        raise ValueError(f"a first layer of {weight.shape[1]} inputs is not {history_length} history steps and 3 "
                         "odometry inputs")
    step = inputs // history_length
    if not 0 <= command_column < step:
        raise ValueError(f"command column {command_column} is outside a history step of {step} inputs")
    magnitude = weight.abs()
    odometry, history = magnitude[:, inputs:].mean().item(), magnitude[:, :inputs].mean().item()
    command = sum(weight[:, h * step + command_column].norm().item() for h in range(history_length)) * command_scale
    vx = weight[:, inputs].norm().item()
    return {"odometry_mean_abs": odometry, "history_mean_abs": history, "odometry_share": odometry / history,
            "odometry_vx_norm": vx, "command_vx_norm": command, "vx_norm_ratio": vx / command}


def _row(checkpoint: str) -> dict:
    from hfplp_newton.deploy import ODOMETRY_ACTOR_GROUPS
    from hfplp_newton.rl.policy import load_run_config
    from hfplp_newton.rl.reparam import policy_step_layout
    from hfplp_newton.rl.runner import load_checkpoint

    cfg, path = load_run_config(checkpoint, device="cpu")
    groups = cfg.train.obs_groups.get("actor")
    if groups != ODOMETRY_ACTOR_GROUPS:
        raise ValueError(f"{path}: its actor reads {groups}, not {ODOMETRY_ACTOR_GROUPS}")
    layout, _ = policy_step_layout(cfg)
    weight = load_checkpoint(path, "cpu")["actor_state_dict"]["mlp.0.weight"]
    scale = cfg.env.observations.scales.get("velocity_command", 1.0)
    return {"checkpoint": path, **input_weights(weight, cfg.env.observations.history_length,
                                                 layout["velocity_command"][0], scale)}


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("checkpoints", nargs="+")
    p.add_argument("--csv", default=None, help="also write the rows here")
    args = p.parse_args(argv)
    rows = []
    for c in args.checkpoints:
        try:
            rows.append(_row(c))
        except (FileNotFoundError, ValueError, KeyError) as err:
            print(f"odometry_weights: error: {err}", file=sys.stderr)
            return 2
    for r in rows:
        print(f"{r['checkpoint']}: odometry mean |w| {r['odometry_mean_abs']:.4f} = {100 * r['odometry_share']:.1f} % of "
              f"the history's {r['history_mean_abs']:.4f}; per m/s its v_x weighs {100 * r['vx_norm_ratio']:.1f} % of "
              f"the command's (column norms {r['odometry_vx_norm']:.3f} / {r['command_vx_norm']:.2f})")
    if args.csv:
        from hfplp_newton.evaluation.common import save_csv

        save_csv(args.csv, rows)
    return 0


if __name__ == "__main__":
    sys.exit(main())
