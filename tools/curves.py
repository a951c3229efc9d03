"""Learning curves from runs' progress.csv: mean +- std over seeds per variant (the paper's Fig. 4), PNG + CSV.

Example:
    hfplp-curves --group "HFPLP-DAAC=logs/hfplp_daac/run_s1,logs/hfplp_daac/run_s2" \\
                 --group "HFPLP-FT=logs/hfplp_ft/run_s1,logs/hfplp_ft/run_s2" --out docs/learning_curves
"""

from __future__ import annotations

import argparse
import os
import sys

import numpy as np

__all__ = ["learning_curves", "main"]


def learning_curves(groups: dict[str, list[str]], metric: str = "mean_reward") -> dict[str, dict[str, np.ndarray]]:
    """Per group: iterations and the mean and std of ``metric`` over its runs (up to the shortest run)."""
    from hfplp_newton.rl.logging import PROGRESS_COLUMNS, read_progress

    if metric not in PROGRESS_COLUMNS:
        raise ValueError(f"unknown metric {metric!r}; progress.csv has {', '.join(PROGRESS_COLUMNS)}")
    out = {}
    for name, runs in groups.items():
        series = []
        for run in runs:
            path = os.path.join(run, "progress.csv")
            if not os.path.isfile(path):
                raise FileNotFoundError(f"{name}: no progress.csv in {run!r}")
            rows = read_progress(path)
            series.append(np.array([r.get(metric, np.nan) for r in rows], dtype=float))
        length = min(len(s) for s in series)
        if length == 0:
            raise ValueError(f"{name}: a run has no progress rows yet")
        data = np.stack([s[:length] for s in series])
        out[name] = {"iteration": np.arange(length), "mean": np.nanmean(data, 0), "std": np.nanstd(data, 0), "runs": len(runs)}
    return out


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(prog="hfplp-curves", description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--group", action="append", default=[], metavar="NAME=RUN[,RUN...]", help="a variant and its runs")
    p.add_argument("--metric", default="mean_reward")
    p.add_argument("--out", default="learning_curves", help="output path without extension (.png and .csv)")
    args = p.parse_args(argv)
    try:
        groups = {}
        for item in args.group:
            if "=" not in item:
                raise ValueError(f"--group {item!r} must be NAME=RUN[,RUN...]")
            name, runs = item.split("=", 1)
            groups[name] = [r for r in runs.split(",") if r]
        if not groups:
            raise ValueError("give at least one --group NAME=RUN[,RUN...]")
        curves = learning_curves(groups, args.metric)
    except (FileNotFoundError, ValueError) as err:
        print(f"hfplp-curves: error: {err}", file=sys.stderr)
        return 2
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from hfplp_newton.evaluation.common import save_csv, save_figure

    fig, ax = plt.subplots(figsize=(7, 4))
    rows = []
    for name, c in curves.items():
        seeds = f"{c['runs']} seed{'s' if c['runs'] != 1 else ''}"
        ax.plot(c["iteration"], c["mean"], label=f"{name} ({seeds})")
        ax.fill_between(c["iteration"], c["mean"] - c["std"], c["mean"] + c["std"], alpha=0.25)
        rows += [{"variant": name, "iteration": int(i), "mean": float(m), "std": float(s)}
                 for i, m, s in zip(c["iteration"], c["mean"], c["std"], strict=True)]
    ax.set_xlabel("iteration")
    ax.set_ylabel(args.metric.replace("_", " "))
    ax.legend(fontsize=8)
    png = save_figure(fig, args.out + ".png")
    csv_path = save_csv(args.out + ".csv", rows)
    print(f"[hfplp-curves] wrote {png} and {csv_path}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
