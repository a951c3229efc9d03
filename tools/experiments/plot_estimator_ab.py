"""Plot the velocity-estimator A/B (tools/experiments/estimator_finetune.sh): left, the own sim's walk speed at a
1 m/s command against the joint damping per arm (``walk_vs_damping.py``'s CSV, mean ± std over an arm's seeds);
right, CENet's velocity estimate against the true speed on flat ground at each damping (``estimator_check.py``'s
CSVs, one per run, named ``..._<arm>_s<seed>.csv``).

Usage: python tools/experiments/plot_estimator_ab.py OUT_PNG WALK_CSV CHECK_CSV [CHECK_CSV ...]
"""

from __future__ import annotations

import csv
import os
import re
import sys

import numpy as np

__all__ = ["estimate_points", "main", "speed_curves"]

_RUN = re.compile(r"_([a-z]+)_s(\d+)\.csv$")


def speed_curves(walk_csv: str) -> dict[str, tuple[list[float], np.ndarray, np.ndarray]]:
    """arm -> (dampings, mean speed, std over seeds) of the own sim's rows; the arm is the policy name less ``_s<N>``."""
    speeds: dict[str, dict[float, list[float]]] = {}
    with open(walk_csv) as f:
        for row in csv.DictReader(f):
            if row["sim"] != "own":
                continue
            arm = re.sub(r"_s\d+$", "", row["policy"])
            speeds.setdefault(arm, {}).setdefault(float(row["damping"]), []).append(float(row["speed_mps"]))
    out = {}
    for arm, by_damping in speeds.items():
        dampings = sorted(by_damping)
        values = [np.array(by_damping[d]) for d in dampings]
        out[arm] = (dampings, np.array([v.mean() for v in values]), np.array([v.std() for v in values]))
    return out


def estimate_points(check_csv: str, command: str = "1") -> tuple[str, list[tuple[float, float, float]]]:
    """(arm, [(damping, true v_x, estimated v_x)]) of the flat walks at ``command`` m/s in one estimator_check CSV.

    Raises ValueError naming the file when its name does not end in ``_<arm>_s<seed>.csv``."""
    match = _RUN.search(os.path.basename(check_csv))
    if match is None:
        raise ValueError(f"{check_csv!r}: name it ..._<arm>_s<seed>.csv")
    points = []
    with open(check_csv) as f:
        for row in csv.DictReader(f):
            found = re.fullmatch(rf"flat, v_x {command} m/s, damping ([\d.]+)", row["condition"])
            if found and row["axis"] == "x":
                points.append((float(found.group(1)), float(row["true_mean_mps"]), float(row["estimate_mean_mps"])))
    return match.group(1), points


def main(argv: list[str]) -> int:
    if len(argv) < 3:
        print(__doc__, file=sys.stderr)
        return 2
    out, walk, checks = argv[0], argv[1], argv[2:]
    for path in (walk, *checks):
        if not os.path.isfile(path):
            print(f"plot_estimator_ab.py: error: no file {path!r}", file=sys.stderr)
            return 2
    from hfplp_newton.evaluation.common import pyplot, save_figure

    plt = pyplot()
    curves = speed_curves(walk)
    estimates = [estimate_points(path) for path in checks]
    colors = {arm: f"C{i}" for i, arm in enumerate(sorted(set(curves) | {arm for arm, _ in estimates}))}
    fig, (left, right) = plt.subplots(1, 2, figsize=(10, 4))
    for arm, (dampings, mean, std) in sorted(curves.items()):
        left.errorbar(dampings, mean, yerr=std, marker="o", capsize=3, label=arm, color=colors[arm])
    left.axhline(1.0, color="k", lw=0.8, ls="--")
    left.set(xlabel="joint damping [N·m·s/rad]", ylabel="walk speed at a 1 m/s command [m/s]", title="own sim")
    left.legend()
    for arm, points in estimates:
        labelled = arm in right.get_legend_handles_labels()[1]
        right.scatter([p[1] for p in points], [p[2] for p in points], color=colors[arm], label=None if labelled else arm)
        for d, t, e in points:
            right.annotate(f"{d:g}", (t, e), fontsize=7, xytext=(3, 3), textcoords="offset points")
    lim = right.get_xlim()
    right.plot(lim, lim, color="k", lw=0.8, ls="--")
    right.set(xlabel="true v_x [m/s]", ylabel="CENet's v_x estimate [m/s]", title="flat, 1 m/s command (labels: damping)")
    right.legend()
    fig.tight_layout()
    save_figure(fig, out)
    print(f"wrote {out}")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
