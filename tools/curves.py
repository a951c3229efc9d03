"""Learning curves from runs' progress.csv: mean +- std over seeds per variant (the paper's Fig. 4), PNG + CSV.

Example:
    hfplp-curves --group "HFPLP-DAAC=logs/hfplp_daac/run_s1,logs/hfplp_daac/run_s2" \\
                 --group "HFPLP-FT=logs/hfplp_ft/run_s1,logs/hfplp_ft/run_s2" --out docs/learning_curves
"""

from __future__ import annotations

import argparse
import os
import sys
import warnings

import numpy as np

from hfplp_newton.tools.cli import parse_named

__all__ = ["joint_plateau", "learning_curves", "main", "plateau_iteration", "progress_values", "ramp_end"]


def learning_curves(groups: dict[str, list[str]], metric: str = "mean_reward") -> dict[str, dict[str, np.ndarray]]:
    """Per group: iterations, the mean and std of ``metric`` and the mean wall time over its runs (up to the
    shortest run). A run is a run folder or a ``.csv`` file with a progress.csv's columns."""
    from hfplp_newton.rl.logging import PROGRESS_COLUMNS, REWARD_TERM_PREFIX, read_progress

    if metric not in PROGRESS_COLUMNS and not metric.startswith(REWARD_TERM_PREFIX):
        raise ValueError(f"unknown metric {metric!r}; progress.csv has {', '.join(PROGRESS_COLUMNS)}"
                         f" and {REWARD_TERM_PREFIX}<term> per reward term")
    out = {}
    for name, runs in groups.items():
        series, walls = [], []
        for run in runs:
            # a run folder, or a progress file itself (a device call's call_logs/<run>_progress.csv)
            path = run if run.endswith(".csv") else os.path.join(run, "progress.csv")
            if not os.path.isfile(path):
                raise FileNotFoundError(f"{name}: no progress.csv in {run!r}" if path != run else f"{name}: no file {run!r}")
            rows = read_progress(path)
            if metric.startswith(REWARD_TERM_PREFIX) and rows and metric not in rows[0]:
                raise ValueError(f"{name}: {run!r} has no column {metric!r} in its progress.csv")
            series.append(progress_values(rows, metric))
            walls.append(np.array([r.get("wall_time_s", np.nan) for r in rows], dtype=float))
        length = min(len(s) for s in series)
        if length == 0:
            raise ValueError(f"{name}: a run has no progress rows yet")
        data = np.stack([s[:length] for s in series])
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", RuntimeWarning)  # iterations left out in every run stay NaN
            wall = np.nanmean(np.stack([w[:length] for w in walls]), 0)
            mean, std = np.nanmean(data, 0), np.nanstd(data, 0)
        out[name] = {"iteration": np.arange(length), "mean": mean, "std": std, "wall_time_s": wall, "runs": len(runs)}
    return out


def progress_values(rows: list[dict[str, float]], metric: str) -> np.ndarray:
    """One run's ``metric`` per iteration from its progress rows, NaN where it is missing; an average over finished
    episodes (mean reward, episode length, a reward term) is NaN on the rows whose episodes a resume cut short."""
    from hfplp_newton.rl.logging import EPISODE_COLUMNS, REWARD_TERM_PREFIX

    values = np.array([r.get(metric, np.nan) for r in rows], dtype=float)
    if metric in EPISODE_COLUMNS or metric.startswith(REWARD_TERM_PREFIX):
        values[np.array([r.get("partial_episodes", 0.0) == 1.0 for r in rows], dtype=bool)] = np.nan
    return values


def ramp_end(disturbance_scale: np.ndarray) -> int | None:
    """The first iteration at which the force ramp is full (``disturbance_scale`` reaches 1), None before that."""
    full = np.flatnonzero(np.asarray(disturbance_scale, dtype=float) >= 1.0 - 1e-6)
    return int(full[0]) if len(full) else None


def plateau_iteration(values: np.ndarray, window: int = 20, fraction: float = 0.95, tail: float = 0.25,
                      start: int = 0, either_way: bool = False) -> int:
    """First iteration at which the trailing ``window``-iteration mean of ``values`` (e.g. mean reward)
    reaches ``fraction`` of the run's final level, where the curve has levelled off.

    ``start`` leaves out the iterations before it, e.g. a curriculum's ramp that changes the task (stage 2's
    force ramp raises the disturbances over its first 200 iterations, so its reward peaks early and falls):
    the curve is judged from ``start`` on, and the iteration returned counts from the run's start.

    Levels are measured from the run's start value, so a curve that starts negative is handled too. The
    curve must be level at the end: its last ``tail`` of the run may change it by at most ``1 - fraction``
    of its rise, so a slow climb or a decline after an early peak is not taken for a plateau. For curves
    where higher is better (reward, terrain level). NaN values (iterations left out, e.g. after a resume)
    are skipped; a window of NaN only holds the level before it.

    ``either_way`` also takes a curve that falls and levels off, its fall measured as the rise is: a terrain
    curriculum lowers the reward as it moves the robots onto harder ground, so in stage 2 the reward settles
    lower while the terrain level climbs (:func:`joint_plateau` judges the two together).

    Raises:
        ValueError: If the run is shorter than ``window``, ends no higher than its start, or still rises
            (or falls) by more than ``1 - fraction`` of its rise over its last ``tail``.
    """
    values = np.asarray(values, dtype=float)
    if not 0 <= start < len(values):
        raise ValueError(f"start must be in [0, {len(values)}) for a run of {len(values)} iterations, got {start}")
    if start:
        return start + plateau_iteration(values[start:], window, fraction, tail, either_way=either_way)
    if not 0.0 < fraction <= 1.0:
        raise ValueError(f"fraction must be in (0, 1], got {fraction}")
    if not 0.0 < tail < 1.0:
        raise ValueError(f"tail must be in (0, 1), got {tail}")
    if window < 1 or len(values) < window:
        raise ValueError(f"need at least window={window} iterations, got {len(values)}")
    smooth = _trailing_mean(values, window)  # smooth[k] ends at iteration k + window - 1
    falls = either_way and smooth[-1] < smooth[0]
    if falls:
        smooth = -smooth  # a fall that levels off, measured as a rise
    rise = smooth[-1] - smooth[0]
    if not rise > 0.0:
        raise ValueError("the curve ends where it starts: no plateau to find" if either_way else
                         "the curve ends no higher than it starts: no plateau to find")
    last = min(max(int(round(tail * len(values))), 1), len(smooth) - 1)
    change = (smooth[-1] - smooth[-1 - last]) / rise
    if abs(change) > 1.0 - fraction:
        if falls:  # the values moved the other way: say so in their own sign
            trend, shown, whole = ("still falling" if change > 0 else "rising"), -change, "fall"
        else:
            trend, shown, whole = ("still rising" if change > 0 else "falling"), change, "rise"
        raise ValueError(f"{trend}: its last {last} iterations changed it by {shown:+.0%} of its {whole} "
                         f"(a plateau allows {1.0 - fraction:.0%})")
    return int(np.argmax(smooth - smooth[0] >= fraction * rise)) + window - 1


def joint_plateau(curves: dict[str, np.ndarray], window: int = 20, start: int = 0) -> tuple[int, dict[str, int]]:
    """The iteration from which every curve of ``curves`` (metric name -> values of one run or a group's mean) has
    levelled off, rising or falling (:func:`plateau_iteration` with ``either_way``): the latest of their plateaus,
    and each one's.

    On a curriculum one curve alone misleads: from iteration 1000 to 1288 of a stage-2 run the terrain level rose
    2.11 -> 2.21 while the reward fell 10.37 -> 10.10 (``docs/benchmarks.md``, 2026-12-25 12:26).

    Raises:
        ValueError: If ``curves`` is empty, or naming every metric that has no plateau and why.
    """
    if not curves:
        raise ValueError("no curves to judge")
    each, missing = {}, []
    for name, values in curves.items():
        try:
            each[name] = plateau_iteration(values, window, start=start, either_way=True)
        except ValueError as err:
            missing.append(f"{name}: {err}")
    if missing:
        raise ValueError("; ".join(missing))
    return max(each.values()), each


def _plateau_starts(groups: dict[str, list[str]], spec: str) -> dict[str, int]:
    """Per group, the iteration ``--plateau-from`` names: a number, or ``ramp``: the first iteration at which the
    group's mean disturbance_scale reaches 1 (the force ramp lasts curriculum_steps env steps, so its end in
    iterations depends on the steps per iteration: 200 at 24, 400 at 12)."""
    if spec != "ramp":
        try:
            start = int(spec)
        except ValueError:
            raise ValueError(f"--plateau-from must be an iteration or 'ramp', got {spec!r}") from None
        return dict.fromkeys(groups, start)
    starts = {}
    for name, c in learning_curves(groups, "disturbance_scale").items():
        starts[name] = ramp_end(c["mean"])
        if starts[name] is None:
            raise ValueError(f"--plateau-from ramp: {name}'s force ramp has not ended (disturbance_scale reaches "
                             f"{np.nanmax(c['mean']):.3f} by iteration {len(c['mean']) - 1})")
    return starts


def _trailing_mean(values: np.ndarray, window: int) -> np.ndarray:
    """Mean of each ``window`` consecutive values, NaN skipped; all-NaN windows take the previous (or next) mean."""
    valid = ~np.isnan(values)
    kernel = np.ones(window)
    sums = np.convolve(np.where(valid, values, 0.0), kernel, mode="valid")
    counts = np.convolve(valid.astype(float), kernel, mode="valid")
    if not counts.any():
        raise ValueError("the curve has no values")
    filled = np.flatnonzero(counts)
    # index of the nearest earlier window with values (the first one for windows before it)
    nearest = filled[np.maximum(np.searchsorted(filled, np.arange(len(counts)), side="right") - 1, 0)]
    return sums[nearest] / counts[nearest]


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(prog="hfplp-curves", description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--group", action="append", default=[], metavar="NAME=RUN[,RUN...]",
                   help="a variant and its runs (run folders, or their progress CSV files)")
    p.add_argument("--metric", default="mean_reward")
    p.add_argument("--out", default="learning_curves", help="output path without extension (.png and .csv)")
    p.add_argument("--plateau", action="store_true", help="locate and mark each curve's plateau (higher-is-better metrics)")
    p.add_argument("--plateau-window", type=int, default=20, help="iterations averaged when locating the plateau")
    p.add_argument("--plateau-from", default="0", metavar="ITER|ramp",
                   help="judge the plateau from this iteration on; 'ramp': from the end of the force ramp, the first "
                        "iteration at which the runs' disturbance_scale reaches 1 (stage 2)")
    p.add_argument("--plateau-with", action="append", default=[], metavar="METRIC",
                   help="judge the plateau jointly with this metric too (repeatable; e.g. terrain_level on a terrain "
                        "curriculum): the latest iteration from which every metric has levelled off, rising or falling")
    p.add_argument("--x-axis", choices=("iteration", "minutes"), default="iteration",
                   help="plot against iterations or against training wall time (runs of different env counts)")
    args = p.parse_args(argv)
    try:
        groups = {}
        for item in args.group:
            name, runs = parse_named(item, "--group NAME=RUN[,RUN...]")
            groups[name] = runs
        if not groups:
            raise ValueError("give at least one --group NAME=RUN[,RUN...]")
        curves = learning_curves(groups, args.metric)
        joint = {m: learning_curves(groups, m) for m in args.plateau_with if m != args.metric}
        starts = _plateau_starts(groups, args.plateau_from)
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
        x = c["iteration"] if args.x_axis == "iteration" else c["wall_time_s"] / 60.0
        (line,) = ax.plot(x, c["mean"], label=f"{name} ({seeds})")
        ax.fill_between(x, c["mean"] - c["std"], c["mean"] + c["std"], alpha=0.25)
        rows += [{"variant": name, "iteration": int(i), "wall_time_s": float(w), "mean": float(m), "std": float(s)}
                 for i, w, m, s in zip(c["iteration"], c["wall_time_s"], c["mean"], c["std"], strict=True)]
        if args.plateau or joint:
            since = f" (judged from iteration {starts[name]})" if starts[name] else ""
            try:
                if joint:
                    it, each = joint_plateau({args.metric: c["mean"], **{m: j[name]["mean"] for m, j in joint.items()}},
                                             args.plateau_window, starts[name])
                else:
                    it = plateau_iteration(c["mean"], args.plateau_window, start=starts[name])
            except ValueError as err:
                print(f"[hfplp-curves] {name}: no plateau: {err}")
                continue
            ax.axvline(x[it], color=line.get_color(), ls=":", lw=1)
            what = (f"the latest of the {args.plateau_window}-iteration means' levelling off: "
                    + ", ".join(f"{m} from {i}" for m, i in each.items())
                    if joint else f"95 % of the final level of the {args.plateau_window}-iteration mean {args.metric}")
            print(f"[hfplp-curves] {name}: plateau at iteration {it}, {c['wall_time_s'][it]:.0f} s of training "
                  f"({what}{since})")
    ax.set_xlabel("iteration" if args.x_axis == "iteration" else "training wall time [min]")
    ax.set_ylabel(args.metric.replace("_", " "))
    ax.legend(fontsize=8)
    png = save_figure(fig, args.out + ".png")
    csv_path = save_csv(args.out + ".csv", rows)
    print(f"[hfplp-curves] wrote {png} and {csv_path}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
