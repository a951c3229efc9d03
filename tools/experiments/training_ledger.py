"""What a table of training runs cost: per run its iterations, env steps, training wall time and env-steps/s, whether it
is at its plateau and where, and the sum over the runs (issue 20: "wall time and env-steps/s per variant, each stage's
time to plateau, and the GPU time the whole table cost").

A run is a run folder or a checkpoint folder with ``config.json`` and ``progress.csv``. Its env steps are iterations x
``env.num_envs`` x ``train.num_steps_per_env`` of its config; its training time is the last ``wall_time_s`` of its
progress (``hfplp-train`` carries it on across resumes, so it is the time of every call's training together, not the
calls' setup or machine start, which ``docs/benchmarks.md`` gives per call). The plateau is
``hfplp-curves --plateau-from ramp --plateau-with terrain_level``'s for a run with a force ramp and a terrain level
(stage 2), the mean reward's alone otherwise.

Usage: python tools/experiments/training_ledger.py OUT.md NAME=RUN [NAME=RUN ...] [--csv OUT.csv]
"""

from __future__ import annotations

import argparse
import json
import os
import re
import sys

import numpy as np

from hfplp_newton.evaluation.common import save_csv
from hfplp_newton.evaluation.report import markdown_table
from hfplp_newton.io import atomic_write_text
from hfplp_newton.rl.logging import read_progress
from hfplp_newton.tools.cli import parse_named_value
from hfplp_newton.tools.curves import joint_plateau, plateau_iteration, progress_values, ramp_end

__all__ = ["ledger_row", "main", "total_row"]


def ledger_row(name: str, run: str, window: int = 20) -> dict:
    """One run's line of the ledger.

    Raises:
        FileNotFoundError: If ``run`` has no ``config.json`` or ``progress.csv``.
        ValueError: If its progress has no rows.
    """
    paths = {f: os.path.join(run, f) for f in ("config.json", "progress.csv")}
    for f, path in paths.items():
        if not os.path.isfile(path):
            raise FileNotFoundError(f"{name}: no {f} in {run!r}")
    with open(paths["config.json"]) as f:
        cfg = json.load(f)
    rows = read_progress(paths["progress.csv"])
    if not rows:
        raise ValueError(f"{name}: {run!r} has no progress rows")
    iterations = int(rows[-1]["iteration"]) + 1
    steps_per_iteration = int(cfg["env"]["num_envs"]) * int(cfg["train"]["num_steps_per_env"])
    wall, reward = progress_values(rows, "wall_time_s"), progress_values(rows, "mean_reward")
    terrain, ramp = progress_values(rows, "terrain_level"), ramp_end(progress_values(rows, "disturbance_scale"))
    try:
        if ramp is not None and np.isfinite(terrain).any():  # stage 2: from the ramp's end, both curves
            it, _ = joint_plateau({"mean_reward": reward, "terrain_level": terrain}, window, ramp)
        else:
            it = plateau_iteration(reward, window)
        plateau = {"plateau_iteration": it, "plateau_s": round(float(wall[it]), 1), "plateau_note": ""}
    except ValueError as err:
        plateau = {"plateau_iteration": None, "plateau_s": None,
                   "plateau_note": re.sub(r" \(a plateau allows \d+%\)", "", str(err))}
    return {"run": name, "iterations": iterations, "env_steps_m": round(iterations * steps_per_iteration / 1e6, 1),
            "training_s": round(float(wall[-1]), 1),  # end to end: the saves and each segment's first iterations too
            "env_steps_per_s": round(iterations * steps_per_iteration / float(wall[-1])), **plateau}


def total_row(rows: list[dict]) -> dict:
    """The ledger's sum: env steps and training time over every run."""
    steps, seconds = sum(r["env_steps_m"] for r in rows), sum(r["training_s"] for r in rows)
    return {"run": f"all {len(rows)} runs", "iterations": sum(r["iterations"] for r in rows),
            "env_steps_m": round(steps, 1), "training_s": round(seconds, 1),
            "env_steps_per_s": round(steps * 1e6 / seconds) if seconds else 0,
            "plateau_iteration": None, "plateau_s": None,
            "plateau_note": f"{sum(r['plateau_iteration'] is not None for r in rows)} of {len(rows)} at their plateau"}


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("out", help="the markdown table to write")
    p.add_argument("runs", nargs="+", metavar="NAME=RUN")
    p.add_argument("--csv", help="also write the rows as CSV")
    args = p.parse_args(argv)
    try:
        rows = [ledger_row(*parse_named_value(item, "NAME=RUN")) for item in args.runs]
    except (FileNotFoundError, ValueError) as err:
        print(f"training_ledger: error: {err}", file=sys.stderr)
        return 2
    rows.append(total_row(rows))
    table = markdown_table(rows)
    atomic_write_text(args.out, table)
    if args.csv:
        save_csv(args.csv, rows)
    print(table, end="")
    return 0


if __name__ == "__main__":
    sys.exit(main())
