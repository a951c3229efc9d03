"""Export a trained policy for deployment: TorchScript and ONNX, through rsl-rl's exporters.

The exported module maps the flat observation (the ``policy`` history; for DAAC the history followed by
the base policy's action; for a DreamWaQ policy that reads the stance odometry the history followed by that
velocity) to actions. A DAAC run's frozen base is exported beside it, in ``base/``.

Example:
    hfplp-export logs/hfplp/<run> --out exported/
"""

from __future__ import annotations

import argparse
import os
import sys

__all__ = ["export", "main"]


def export(checkpoint: str, out_dir: str, formats: list[str]) -> list[str]:
    """Write ``policy.pt`` and/or ``policy.onnx`` for ``checkpoint`` into ``out_dir``, with ``deploy.json``
    (:class:`~hfplp_newton.deploy.DeploySpec`: what a deploy loop needs); returns the paths."""
    from hfplp_newton.rl.policy import load_policy, load_run_config
    from hfplp_newton.tasks import make_env

    cfg, ckpt = load_run_config(checkpoint, ["env.terrain.kind=plane"], "cpu")
    cfg.env.num_envs = 1
    env = make_env(cfg, "cpu")
    _, runner = load_policy(cfg, ckpt, env, "cpu")
    from hfplp_newton.deploy import spec_from_config

    base = getattr(env, "env", env)
    lay = base.sim.layout
    os.makedirs(out_dir, exist_ok=True)
    spec = spec_from_config(cfg, lay.joint_names, lay.default_joint_pos, lay.torque_limits,
                            base.sim.actuator.tau_offset.cpu().numpy(), base.leg_odometry.chains)
    written = []
    if "jit" in formats:
        runner.export_policy_to_jit(out_dir, "policy.pt")
        written.append(os.path.join(out_dir, "policy.pt"))
    if "onnx" in formats:
        runner.export_policy_to_onnx(out_dir, "policy.onnx")
        written.append(os.path.join(out_dir, "policy.onnx"))
    written.append(spec.save(os.path.join(out_dir, "deploy.json")))
    if cfg.daac.base_checkpoint:
        # a DAAC policy compensates on top of its frozen base: the deploy loop runs both
        written += export(cfg.daac.base_checkpoint, os.path.join(out_dir, "base"), formats)
    return written


def main(argv: list[str] | None = None) -> int:
    from hfplp_newton.config import ConfigError

    p = argparse.ArgumentParser(prog="hfplp-export", description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("checkpoint", help="checkpoint file or run directory")
    p.add_argument("--out", default=None, help="output folder (default: <run>/exported)")
    p.add_argument("--format", nargs="+", default=["jit", "onnx"], choices=["jit", "onnx"])
    args = p.parse_args(argv)
    try:
        from hfplp_newton.rl.runner import find_checkpoint

        out = args.out or os.path.join(os.path.dirname(os.path.abspath(find_checkpoint(args.checkpoint))), "exported")
        paths = export(args.checkpoint, out, args.format)
    except (ConfigError, FileNotFoundError, ValueError) as err:
        print(f"hfplp-export: error: {err}", file=sys.stderr)
        return 2
    for path in paths:
        print(f"[hfplp-export] wrote {path}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
