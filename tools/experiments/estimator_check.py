"""How well DreamWaQ's CENet estimates the base velocity its policy acts on: in the run's own training conditions
(terrain, commands, randomization and forces as trained: rms error and R² per axis), and on flat ground at fixed
commands and joint dampings (nominal otherwise: the true and the estimated speed along v_x). A policy whose speed
follows the joint damping while its estimate does not cannot close the loop on its speed.

Usage: python tools/experiments/estimator_check.py [--envs 64] [--seconds 8] [--damping 0,2,4] [--commands 0.5,1,1.5]
           OUT_CSV RUN          (RUN: a DreamWaQ run folder or checkpoint, a task with CENet)
Writes one row per condition to OUT_CSV and prints them.
"""

from __future__ import annotations

import argparse
import math
import os
import sys

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from estimator_capacity import collect, error_stats  # noqa: E402
from walk_vs_damping import parse_dampings  # noqa: E402

__all__ = ["add_flat_walk_arguments", "check_flat_walk_arguments", "estimate_rollout", "main", "policy_steps"]

SETTLE_S = 2.0
"""Seconds from the reset before the estimate is compared (the start from standstill)."""


def add_flat_walk_arguments(p: argparse.ArgumentParser, envs: int) -> None:
    """The options of a tool that walks a policy on flat ground at fixed joint dampings: ``--envs`` (default
    ``envs``), ``--seconds`` and ``--damping``."""
    p.add_argument("--envs", type=int, default=envs, help="envs per condition (default: %(default)s)")
    p.add_argument("--seconds", type=float, default=8.0, help=f"rollout length [s], the first {SETTLE_S:g} s left out (default: %(default)s)")
    p.add_argument("--damping", default="0,2,4", help="flat-ground joint dampings [N·m·s/rad] (default: %(default)s)")


def check_flat_walk_arguments(p: argparse.ArgumentParser, args) -> list[float]:
    """The dampings of ``add_flat_walk_arguments``'s options; a bad value is a parser error naming it."""
    if args.envs < 1:
        p.error(f"--envs must be at least 1, got {args.envs}")
    if not (math.isfinite(args.seconds) and args.seconds > SETTLE_S):
        p.error(f"--seconds must be above {SETTLE_S:g} s, got {args.seconds}")
    try:
        return parse_dampings(args.damping, "--damping")
    except ValueError as err:
        p.error(str(err))


def policy_steps(run: str, seconds: float) -> tuple[int, int]:
    """``(settle, steps)``: the run's policy steps in ``SETTLE_S`` and in ``seconds``."""
    from hfplp_newton.rl.policy import load_run_config

    sim = load_run_config(run, [], "cpu")[0].env.sim
    dt = sim.dt * sim.decimation  # the run's policy step [s]
    return int(round(SETTLE_S / dt)), int(round(seconds / dt))


def estimate_rollout(run: str, overrides: list[str], seconds: float, command: float | None = None):
    """Roll the run's deterministic policy out in its env with ``overrides``; returns ``(estimate, true)``, each
    (samples, 3) [m/s] in the base frame, over the steps after ``SETTLE_S``. ``command``: a fixed v_x [m/s].

    Raises ValueError naming the run if its actor has no CENet (``estimator``)."""
    settle, steps = policy_steps(run, seconds)
    data = collect(run, overrides, steps, command=command, cenet=True)
    return data["cenet"][settle:].reshape(-1, 3), data["velocity"][settle:].reshape(-1, 3)


def _row(condition: str, estimate, true, axis: int) -> dict:
    rms, r2 = error_stats(estimate[:, axis], true[:, axis])
    return {"condition": condition, "axis": "xyz"[axis], "true_mean_mps": float(true[:, axis].mean()),
            "estimate_mean_mps": float(estimate[:, axis].mean()), "rms_error_mps": rms, "r2": r2}


def main(argv: list[str]) -> int:
    from hfplp_newton.evaluation.common import save_csv
    from hfplp_newton.evaluation.rollout import nominal_overrides

    p = argparse.ArgumentParser(prog="estimator_check.py", description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    add_flat_walk_arguments(p, envs=64)
    p.add_argument("--commands", default="0.5,1,1.5", help="flat-ground v_x commands [m/s] (default: %(default)s)")
    p.add_argument("out", metavar="OUT_CSV")
    p.add_argument("run", metavar="RUN")
    args = p.parse_args(argv)
    dampings = check_flat_walk_arguments(p, args)
    try:
        commands = [float(c) for c in args.commands.split(",")]
    except ValueError:
        commands = [math.nan]
    if not all(math.isfinite(c) for c in commands):
        p.error(f"--commands takes comma-separated finite speeds [m/s], got {args.commands!r}")
    if not os.path.exists(args.run):
        print(f"estimator_check.py: error: no run folder or checkpoint {args.run!r}", file=sys.stderr)
        return 2
    try:
        rows = []
        estimate, true = estimate_rollout(args.run, [f"env.num_envs={args.envs}"], args.seconds)
        rows += [_row("as trained", estimate, true, axis) for axis in range(3)]
        for d in dampings:
            for c in commands:
                estimate, true = estimate_rollout(args.run, [*nominal_overrides(args.envs, 0), f"env.domain_rand.joint_damping=[{d},{d}]"],
                                                  args.seconds, command=c)
                rows.append(_row(f"flat, v_x {c:g} m/s, damping {d:g}", estimate, true, 0))
    except ValueError as err:
        print(f"estimator_check.py: error: {err}", file=sys.stderr)
        return 2
    save_csv(args.out, rows)
    for r in rows:
        print(f"{r['condition']:32s} v_{r['axis']}: true {r['true_mean_mps']:6.3f}  estimate {r['estimate_mean_mps']:6.3f}  "
              f"rms error {r['rms_error_mps']:.3f} m/s  R2 {r['r2']:.3f}", flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
