"""Walk error against passive joint damping (``joint_damping_sweep.sh`` CSVs), mean ± std over seeds.

Usage: python tools/experiments/plot_damping_sweep.py OUT_PNG "LABEL=a.csv,b.csv" ["LABEL=c.csv" ...]
Prints one Markdown row per label (mean ± std at every damping) and writes the figure.
"""

from __future__ import annotations

import sys

import numpy as np

from hfplp_newton.io import read_csv_rows
from hfplp_newton.tools.cli import parse_named


def read_sweeps(spec: str) -> tuple[str, np.ndarray, np.ndarray]:
    """``LABEL=a.csv,b.csv`` -> (label, dampings, errors of shape (seeds, dampings))."""
    label, files = parse_named(spec, "LABEL=CSV[,CSV...]")
    curves = []
    for path in files:
        rows = read_csv_rows(path, ("joint_damping_nms_per_rad", "vel_tracking_error_mps"))
        curves.append({float(r["joint_damping_nms_per_rad"]): float(r["vel_tracking_error_mps"]) for r in rows})
    dampings = sorted(curves[0])
    if any(sorted(c) != dampings for c in curves):
        raise ValueError(f"{label}: the CSVs {','.join(files)!r} do not sweep the same dampings")
    return label, np.array(dampings), np.array([[c[d] for d in dampings] for c in curves])


def main(argv: list[str]) -> int:
    if len(argv) < 2:
        print(__doc__, file=sys.stderr)
        return 2
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from hfplp_newton.evaluation.common import save_figure

    fig, ax = plt.subplots(figsize=(6, 4))
    for spec in argv[1:]:
        label, x, err = read_sweeps(spec)
        mean, std = err.mean(axis=0), err.std(axis=0)
        ax.errorbar(x, mean, yerr=std, marker="o", capsize=3, label=f"{label} ({len(err)} seed{'s' * (len(err) > 1)})")
        cells = " | ".join(f"{m:.3f} ± {s:.3f}" for m, s in zip(mean, std, strict=True))
        print(f"| {label} | {cells} |")
    ax.axvline(2.0, color="grey", ls=":", lw=1)
    ax.text(2.02, ax.get_ylim()[1] * 0.95, "shipped MJCF", fontsize=7, va="top", color="grey")
    ax.set_xlabel("passive joint damping [N·m·s/rad] (all else nominal)")
    ax.set_ylabel("walk error at v_x = 1 m/s [m/s]")
    ax.legend(fontsize=7)
    save_figure(fig, argv[0])
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
