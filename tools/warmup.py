"""Compile a task's Warp kernels into the kernel cache, in parallel, before the first training run.

Warp compiles each module on first use, one after another. On heightfield terrain MuJoCo-Warp adds one
collision kernel per geometry type touching the terrain, each taking over a minute to compile for a GPU.
This tool builds a two-world env once per ``env.robot.terrain_collision_shapes`` pattern, each in its
own process, so those kernels compile side by side; later runs load them from the cache
(``~/.cache/warp``).

Example:
    hfplp-warmup --task hfplp --device cuda
"""

from __future__ import annotations

import argparse
import json
import subprocess
import sys
import time

__all__ = ["main", "warm"]


def warm(task: str, device: str, overrides: list[str], steps: int = 2) -> float:
    """Build a two-world env of ``task`` and step it; returns the seconds it took."""
    from hfplp_newton.config import load_task
    from hfplp_newton.env import LocomotionEnv

    t0 = time.monotonic()
    cfg = load_task(task, overrides)
    cfg.env.num_envs = 2
    env = LocomotionEnv(cfg.env, device)
    for _ in range(steps):
        env.step(env.actions)
    return time.monotonic() - t0


def _child(args: argparse.Namespace, pattern: str | None) -> list[str]:
    cmd = [sys.executable, "-m", "hfplp_newton.tools.warmup", "--task", args.task, "--device", args.device, "--single"]
    for text in args.overrides:
        cmd += ["--set", text]
    if pattern is not None:
        cmd += ["--set", f"env.robot.terrain_collision_shapes={json.dumps([pattern])}"]
    return cmd


def main(argv: list[str] | None = None) -> int:
    from hfplp_newton.config import ConfigError, load_task

    p = argparse.ArgumentParser(prog="hfplp-warmup", description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--task", default="hfplp", help="task name or TOML path")
    p.add_argument("--device", default="auto", help="auto | cpu | cuda | cuda:N")
    p.add_argument("--set", dest="overrides", action="append", default=[], metavar="KEY=VALUE")
    p.add_argument("--single", action="store_true", help=argparse.SUPPRESS)  # one env build, in this process
    args = p.parse_args(argv)
    try:
        cfg = load_task(args.task, args.overrides)
        if args.single:
            from hfplp_newton.device import resolve_device

            print(f"[hfplp-warmup] built and stepped in {warm(args.task, resolve_device(args.device), args.overrides):.1f} s")
            return 0
    except (ConfigError, FileNotFoundError, ValueError) as err:
        print(f"hfplp-warmup: error: {err}", file=sys.stderr)
        return 2
    # one process per terrain-touching pattern (its collision kernels), plus the task as configured
    patterns = list(cfg.env.robot.terrain_collision_shapes) if cfg.env.terrain.kind == "heightfield" else []
    t0 = time.monotonic()
    jobs = [(pat, subprocess.Popen(_child(args, pat))) for pat in patterns]
    failed = [pat for pat, job in jobs if job.wait() != 0]
    if failed:
        print(f"hfplp-warmup: error: the env failed to build with terrain_collision_shapes {failed}", file=sys.stderr)
        return 1
    if subprocess.call(_child(args, None)) != 0:
        return 1
    print(f"[hfplp-warmup] {args.task} kernels cached in {time.monotonic() - t0:.0f} s ({len(patterns)} parallel builds)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
