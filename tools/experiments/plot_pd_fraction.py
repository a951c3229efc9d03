"""Walk error against the motors' Kp, one panel per policy, one line per pd_fraction (``hfplp-sim2sim --sweep kp
--pd-fraction A --csv DIR/<policy>_pd<A>.csv``): how the re-expression of the deploy loop flattens the Kp curve.

Usage: python tools/experiments/plot_pd_fraction.py OUT.png DIR POLICY [POLICY ...] [--fractions 1,0.5,0.25]
"""

from __future__ import annotations

import argparse
import csv
import math
import os
import sys

__all__ = ["main", "read_sweep"]


def read_sweep(path: str) -> tuple[list[float], list[float], int]:
    """(Kp values, walk errors, falls) of one ``--sweep kp`` CSV."""
    with open(path) as f:
        rows = list(csv.DictReader(f))
    if not rows or "value" not in rows[0]:
        raise ValueError(f"{path}: not a hfplp-sim2sim --sweep kp table")
    return ([float(r["value"]) for r in rows], [float(r["vel_tracking_error_mps"]) for r in rows],
            sum(int(r["fell"]) for r in rows))


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("out")
    p.add_argument("folder")
    p.add_argument("policies", nargs="+")
    p.add_argument("--fractions", default="1,0.5,0.25")
    args = p.parse_args(argv)
    fractions = args.fractions.split(",")
    paths = {(c, a): os.path.join(args.folder, f"{c}_pd{a}.csv") for c in args.policies for a in fractions}
    missing = [path for path in paths.values() if not os.path.isfile(path)]
    if missing:
        p.error(f"no sweep table {missing[0]}")
    from hfplp_newton.evaluation.common import pyplot, save_figure

    plt = pyplot()
    cols = min(4, len(args.policies))
    rows = math.ceil(len(args.policies) / cols)
    fig, axes = plt.subplots(rows, cols, figsize=(3.2 * cols, 2.8 * rows), sharey=True, squeeze=False)
    for k, c in enumerate(args.policies):
        ax = axes[k // cols][k % cols]
        for a in fractions:
            kp, err, falls = read_sweep(paths[(c, a)])
            ax.plot(kp, err, "o-", ms=3, label=f"alpha {a}" + (f" ({falls} falls)" if falls else ""))
        ax.axvline(20.0, color="k", ls=":", lw=1)
        ax.set_title(c, fontsize=9)
        ax.set_xlabel("Kp of the motors [N·m/rad]", fontsize=8)
        ax.legend(fontsize=7)
    for k in range(len(args.policies), rows * cols):
        axes[k // cols][k % cols].axis("off")
    for r in range(rows):
        axes[r][0].set_ylabel("walk error at 1 m/s [m/s]", fontsize=8)
    fig.tight_layout()
    save_figure(fig, args.out)
    print(f"[plot_pd_fraction] wrote {args.out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
