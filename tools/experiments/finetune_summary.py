"""The table of a fine-tune comparison (tools/experiments/paper_terms_finetune.sh): per candidate, mean +- std
over its seeds at one iteration, from each run's folder of checks.

A folder DIR/<candidate>_s<seed>/ holds the run's progress.csv and walk_test.csv (every kept checkpoint; a
folder without walk_test.csv is skipped, with a note) and,
of the checkpoint at --iteration, joint_report.csv, sim2sim.csv and, if made, reward_report.csv
(hfplp-play --joint-report / --reward-report, hfplp-sim2sim --scenario walk push).

With --trend OUT it also writes OUT.png and OUT.csv: per candidate, mean +- std over its seeds at every
walk-tested checkpoint of the walk error and the stance legs' rms(q_ref - q) and tau_ff share (the
walk test's stance columns, hfplp-play --walk-test since 2026-12-18), beside the acceptance targets.

A candidate whose runs are a second phase (fine-tuned from iteration N of another run) takes --start CAND=N:
its iterations then count from N, so that both phases are compared at the same total (--iteration and the
trend's x axis).

Usage: python tools/experiments/finetune_summary.py DIR [DIR ...] [--iteration 600] [--window 10] [--trend OUT]
                                                              [--start CANDIDATE=ITERATION ...]
"""

from __future__ import annotations

import argparse
import math
import os
import re
import sys

import numpy as np

from hfplp_newton.evaluation.joint_report import stance_row
from hfplp_newton.evaluation.seeds import seed_mean_std
from hfplp_newton.io import read_csv_rows
from hfplp_newton.tools.cli import parse_named_value

COLUMNS = (
    ("walk_error", "walk test error [m/s]"),
    ("stance_rms", "stance rms(q_ref - q) [rad]"),
    ("tau_ff_share", "stance tau_ff share"),
    ("sim2sim_walk", "sim2sim walk error [m/s]"),
    ("sim2sim_push", "sim2sim push error [m/s]"),
    ("action_std", "action std"),
    ("reward", "training reward"),
    ("terrain", "terrain level"),
    ("clipped", "steps clipped at 0 (sampled)"),
)


def _starts(specs: list[str]) -> dict[str, int]:
    out = {}
    for spec in specs:
        form = "--start CANDIDATE=ITERATION (an iteration count)"
        cand, iteration = parse_named_value(spec, form)
        if not iteration.isdigit():
            raise ValueError(f"expected {form}, got {spec!r}")
        out[cand] = int(iteration)
    return out


def run_values(folder: str, iteration: int, window: int) -> dict[str, float]:
    """The table's values of one run (NaN where a file is missing; an error where the run fell is inf)."""
    out = {key: float("nan") for key, _ in COLUMNS}
    walk = {int(r["iteration"]): r for r in read_csv_rows(os.path.join(folder, "walk_test.csv"))}
    if iteration not in walk:
        raise ValueError(f"{folder}: walk_test.csv has no row for iteration {iteration} (has {sorted(walk)})")
    out["walk_error"] = math.inf if int(walk[iteration]["falls"]) else float(walk[iteration]["vel_tracking_error_mps"])
    joint_path = os.path.join(folder, "joint_report.csv")
    stance = stance_row(read_csv_rows(joint_path), joint_path)
    out["stance_rms"], out["tau_ff_share"] = float(stance["rms_q_err_rad"]), float(stance["tau_ff_share"])
    s2s = read_csv_rows(os.path.join(folder, "sim2sim.csv"))
    for scenario in ("walk", "push"):  # the push: one row per trial (hfplp-sim2sim --push-trials)
        mine = [r for r in s2s if r["scenario"] == scenario]
        if mine:
            fell = any(int(r["fell"]) for r in mine)
            out[f"sim2sim_{scenario}"] = math.inf if fell else float(np.mean([float(r["vel_tracking_error_mps"]) for r in mine]))
    progress = [r for r in read_csv_rows(os.path.join(folder, "progress.csv"))
                if iteration - window < float(r["iteration"]) <= iteration]
    for key, column in (("action_std", "action_std"), ("reward", "mean_reward"), ("terrain", "terrain_level")):
        values = [float(r[column]) for r in progress if r.get(column) not in (None, "", "nan")]
        out[key] = float(np.mean(values)) if values else float("nan")
    report = os.path.join(folder, "reward_report.csv")
    if os.path.isfile(report):
        out["clipped"] = float(next(r for r in read_csv_rows(report) if r["term"] == "clipped_steps")["sampled_per_s"])
    return out


TREND_COLUMNS = (("vel_tracking_error_mps", "walk test error [m/s]", "walk_error_mps"),
                 ("stance_rms_q_err_rad", "stance rms(q_ref - q) [rad]", "stance_rms_q_err_rad"),
                 ("stance_tau_ff_share", "stance tau_ff share", "stance_tau_ff_share"))
"""walk_test.csv column, axis label, acceptance criterion (its target is drawn)."""


def trend(folders: dict[str, list[str]], starts: dict[str, int] | None = None) -> list[dict]:
    """Per candidate and walk-tested iteration that all its seeds share: mean and std over the seeds of
    each :data:`TREND_COLUMNS` column (a fallen walk counts as it measured). ``starts[cand]`` is added to
    a second phase's iterations."""
    starts = starts or {}
    rows = []
    for cand, runs in folders.items():
        tables = []
        for folder in runs:
            walk = read_csv_rows(os.path.join(folder, "walk_test.csv"))
            missing = [col for col, _, _ in TREND_COLUMNS if col not in walk[0]]  # read_csv_rows: never empty
            if missing:
                raise ValueError(f"{folder}: walk_test.csv has no stance columns {missing} (re-run hfplp-play --walk-test)")
            tables.append({int(r["iteration"]): r for r in walk})
        for it in sorted(set.intersection(*(set(t) for t in tables))):
            rows.append({"candidate": cand, "iteration": it + starts.get(cand, 0), "seeds": len(runs),
                         **seed_mean_std([t[it] for t in tables], (col for col, _, _ in TREND_COLUMNS))})
    return rows


def plot_trend(rows: list[dict], out: str) -> None:
    from hfplp_newton.evaluation.acceptance import TARGETS
    from hfplp_newton.evaluation.common import pyplot, save_csv, save_figure

    plt = pyplot()
    fig, axes = plt.subplots(1, len(TREND_COLUMNS), figsize=(4.2 * len(TREND_COLUMNS), 3.4))
    for ax, (col, label, criterion) in zip(axes, TREND_COLUMNS, strict=True):
        for cand in dict.fromkeys(r["candidate"] for r in rows):
            mine = [r for r in rows if r["candidate"] == cand]
            it = np.array([r["iteration"] for r in mine])
            m, s = (np.array([r[f"{col}_{k}"] for r in mine]) for k in ("mean", "std"))
            ax.plot(it, m, marker="o", ms=3, label=f"{cand} ({mine[0]['seeds']})")
            ax.fill_between(it, m - s, m + s, alpha=0.2)
        ax.axhline(TARGETS[criterion][1], color="k", ls="--", lw=1, label=f"target {TARGETS[criterion][0]} {TARGETS[criterion][1]:g}")
        ax.set_xlabel("iteration")
        ax.set_ylabel(label)
    axes[0].legend(fontsize=7)
    fig.tight_layout()
    save_figure(fig, out + ".png")
    save_csv(out + ".csv", rows)


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("dir", nargs="+", help="folders of <candidate>_s<seed> check folders (their candidates are pooled)")
    p.add_argument("--iteration", type=int, default=600)
    p.add_argument("--window", type=int, default=10, help="iterations of progress.csv averaged, ending at --iteration")
    p.add_argument("--trend", metavar="OUT", default=None, help="also write OUT.png and OUT.csv: the walk test's columns "
                   "at every checkpoint, mean +- std over seeds per candidate")
    p.add_argument("--start", metavar="CANDIDATE=ITERATION", action="append", default=[],
                   help="CANDIDATE's runs are a second phase begun at ITERATION: count its iterations from there")
    args = p.parse_args(argv)
    runs: dict[str, list[dict[str, float]]] = {}
    folders: dict[str, list[str]] = {}
    try:
        starts = _starts(args.start)
        for folder in (os.path.join(d, name) for d in args.dir for name in sorted(os.listdir(d))):
            m = re.fullmatch(r"(.+)_s(\d+)", os.path.basename(folder))
            if m and os.path.isdir(folder):
                if not os.path.isfile(os.path.join(folder, "walk_test.csv")):
                    # a run's record without checks (e.g. the config and progress of a resumed run)
                    print(f"finetune_summary.py: skipped {folder}: no walk_test.csv", file=sys.stderr)
                    continue
                own = args.iteration - starts.get(m.group(1), 0)
                runs.setdefault(m.group(1), []).append(run_values(folder, own, args.window))
                folders.setdefault(m.group(1), []).append(folder)
        unknown = sorted(set(starts) - set(runs))
        if unknown:
            raise ValueError(f"--start names no candidate of {' '.join(args.dir)}: {unknown} (has {sorted(runs)})")
        if args.trend and runs:
            plot_trend(trend(folders, starts), args.trend)
            print(f"wrote {args.trend}.png and {args.trend}.csv")
    except (OSError, ValueError, StopIteration, KeyError) as err:
        print(f"finetune_summary.py: error: {err}", file=sys.stderr)
        return 2
    if not runs:
        print(f"finetune_summary.py: error: no <candidate>_s<seed> folders in {' '.join(args.dir)!r}", file=sys.stderr)
        return 2
    print(f"iteration {args.iteration}; mean ± std over the (n) seeds; 'fell in k of n' where a run fell")
    print("| candidate | " + " | ".join(label for _, label in COLUMNS) + " |")
    print("| --- " * (len(COLUMNS) + 1) + "|")
    for cand, values in runs.items():
        cells = []
        for key, _ in COLUMNS:
            v = np.array([r[key] for r in values])
            if np.any(np.isinf(v)):
                cells.append(f"fell in {int(np.sum(np.isinf(v)))} of {len(v)}")
            elif np.all(np.isnan(v)):
                cells.append("-")
            else:
                cells.append(f"{np.nanmean(v):.3f} ± {np.nanstd(v):.3f}")
        print(f"| {cand} ({len(values)}) | " + " | ".join(cells) + " |")
    return 0


if __name__ == "__main__":
    sys.exit(main())
