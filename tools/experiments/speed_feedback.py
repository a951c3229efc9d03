"""An HFPLP checkpoint with a proportional loop on the base speed closed through the stance odometry
(``reparam.add_speed_feedback``): the policy acts on the command c + GAIN (c - v) in v_x and v_y, v the stance legs'
odometry. A checkpoint that does not read the odometry yet is given it first, at zero weight
(``reparam.add_odometry_input``). The result is a run folder (config.json, progress.csv, the checkpoint without its
optimizer state) that hfplp-play, hfplp-export, hfplp-sim2sim and ``hfplp-train --fine-tune`` take like any other;
its export asks the deploy loop for the odometry, and its config records the gain (``train.speed_feedback_gain``).
A fine-tune from a stage-1 run closes the same loop at its start with ``--set train.speed_feedback_gain=K``.

Why: every closing's speed follows the joint damping it meets, by 0.18-0.24 m/s per N·m·s/rad, and a policy trained on
the odometry input gives it 2.5 % of the command's weight (docs/training.md, 2026-12-25).

``--fade-in S`` fades the odometry the loop reads in from the command over the first S seconds after each reset, so
the loop asks for the command itself at the start from standstill (seed 3's closing with the loop fell in 13 of 64
walks without it, in none with S = 1; docs/training.md, 2026-12-25 08:55).

``--axes x`` (or ``y``) corrects one component of the command alone (``train.speed_feedback_axes``).

Usage: python tools/experiments/speed_feedback.py SRC DST --gain K [--fade-in S] [--axes xy|x|y]
       (SRC: a run folder, its newest checkpoint, or a checkpoint file with config.json beside it; DST: a new folder)
"""

from __future__ import annotations

import argparse
import copy
import os
import shutil
import sys

__all__ = ["main", "write_speed_feedback"]


def write_speed_feedback(src: str, dst: str, gain: float, fade_in_s: float = 0.0, axes: str = "xy") -> str:
    """Write ``src`` with the speed loop at ``gain`` as the run folder ``dst`` (which must not exist); returns the
    checkpoint written. ``fade_in_s`` > 0: the odometry the loop reads fades in from the command over that many
    seconds after each reset (``env.observations.odometry_fade_in_s``, which the folder's config and its export
    carry). ``axes``: the command components the loop corrects (``train.speed_feedback_axes``: "xy", "x" or "y")."""
    from hfplp_newton.config import ConfigError, config_to_dict
    from hfplp_newton.deploy import ODOMETRY_ACTOR_GROUPS
    from hfplp_newton.io import atomic_torch_save, atomic_write_json
    from hfplp_newton.leg_kinematics import check_fade_in
    from hfplp_newton.rl.policy import load_run_config
    from hfplp_newton.rl.reparam import adapt_for_fine_tune
    from hfplp_newton.rl.runner import load_checkpoint

    try:  # the env's and the deploy loop's rule for the fade
        fade_in_s = check_fade_in(fade_in_s, "--fade-in")
    except ValueError as err:
        raise ConfigError(str(err)) from None
    if os.path.exists(dst):
        raise ConfigError(f"{dst!r} exists: the speed-loop checkpoint needs a new folder")
    cfg, path = load_run_config(src)
    if cfg.train.speed_feedback_gain:
        raise ConfigError(f"{path} carries a speed loop of gain {cfg.train.speed_feedback_gain:g} already")
    # what a fine-tune with the loop starts from: the odometry input where it has none, then the loop; cfg is updated
    # to match, so the folder's config records both (a fine-tune from it keeps the loop)
    looped = copy.deepcopy(cfg)
    looped.train.obs_groups["actor"] = list(ODOMETRY_ACTOR_GROUPS)
    looped.train.speed_feedback_gain, looped.train.speed_feedback_axes = gain, axes
    data, _ = adapt_for_fine_tune(cfg, looped, load_checkpoint(path, "cpu"), source=path)
    cfg.env.observations.odometry_fade_in_s = fade_in_s
    os.makedirs(dst)
    atomic_write_json(os.path.join(dst, "config.json"), config_to_dict(cfg))
    progress = os.path.join(os.path.dirname(path), "progress.csv")
    if os.path.isfile(progress):  # hfplp-play's walk test reads the training time beside the checkpoint
        shutil.copy2(progress, os.path.join(dst, "progress.csv"))
    out = os.path.join(dst, os.path.basename(path))
    atomic_torch_save({k: v for k, v in data.items() if k != "optimizer_state_dict"}, out)
    return out


def main(argv: list[str] | None = None) -> int:
    from hfplp_newton.config import ConfigError

    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("src")
    p.add_argument("dst")
    p.add_argument("--gain", type=float, required=True, help="the loop's gain K (0: the odometry input alone)")
    p.add_argument("--fade-in", type=float, default=0.0, metavar="S",
                   help="seconds after each reset over which the odometry the loop reads fades in from the command "
                        "(env.observations.odometry_fade_in_s; default 0)")
    p.add_argument("--axes", default="xy", help="the command components the loop corrects: xy (default), x or y "
                   "(train.speed_feedback_axes)")
    args = p.parse_args(argv)
    try:
        out = write_speed_feedback(args.src, args.dst, args.gain, args.fade_in, args.axes)
    except (ConfigError, FileNotFoundError) as err:
        print(f"speed_feedback: error: {err}", file=sys.stderr)
        return 2
    print(f"[speed_feedback] wrote {out} (gain {args.gain:g} on {args.axes}"
          + (f", fade-in {args.fade_in:g} s)" if args.fade_in else ")"))
    return 0


if __name__ == "__main__":
    sys.exit(main())
