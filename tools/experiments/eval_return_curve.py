"""A deterministic learning curve (issue 20): ``hfplp-eval --scenario return`` of one run's checkpoints, per variant.

The training reward of stage 2 falls while its terrain curriculum climbs, so it has no plateau to find. The
evaluation return of the policy mean (the same 40 commands, seed, forces at full scale and starting terrain for
every checkpoint) does not move with the curriculum. Evaluate each checkpoint of the run into a directory of its own,
then give this script each ``evaluation_return.csv`` with the checkpoint's iteration; it writes per (variant,
iteration) the mean return, its std over episodes and the falls, as a CSV, a PNG (return against iteration, one line
per variant) and a Markdown table.

Usage:
    hfplp-eval --policy "HFPLP-DAAC=RUN_DIR/model_582.pt" --scenario return --out DIR582   # and so on
    python tools/experiments/eval_return_curve.py OUT_PREFIX 582=DIR582/evaluation_return.csv [ITERATION=CSV ...]
"""

from __future__ import annotations

import argparse
import statistics
from collections import defaultdict

from hfplp_newton.evaluation.common import pyplot, save_csv, save_figure
from hfplp_newton.io import atomic_write_text, read_csv_rows

__all__ = ["curve_rows", "main", "parse_point"]


def parse_point(text: str) -> tuple[int, str]:
    """``"582=DIR/evaluation_return.csv"`` -> (582, path); raises ValueError naming a bad one."""
    iteration, sep, path = text.partition("=")
    if not sep or not path or not iteration.isdigit():
        raise ValueError(f"{text!r} is not ITERATION=CSV")
    return int(iteration), path


def curve_rows(points: list[tuple[int, str]]) -> list[dict]:
    """One row per (variant, iteration), sorted: episodes, mean return, its std over episodes, falls."""
    returns: dict[tuple[str, int], list[float]] = defaultdict(list)
    falls: dict[tuple[str, int], int] = defaultdict(int)
    for iteration, path in points:
        for row in read_csv_rows(path, ("variant", "return", "fell"), "hfplp-eval --scenario return"):
            key = (row["variant"], iteration)
            returns[key].append(float(row["return"]))
            falls[key] += row["fell"] == "True"
    return [
        {"variant": v, "iteration": it, "episodes": len(r), "return": round(statistics.mean(r), 3),
         "return_episode_std": round(statistics.pstdev(r), 3), "falls": falls[(v, it)]}
        for (v, it), r in sorted(returns.items())
    ]


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("out", help="output path without extension (.csv, .png, .md)")
    p.add_argument("points", nargs="+", metavar="ITERATION=CSV", help="a checkpoint's iteration and its "
                   "evaluation_return.csv (hfplp-eval --scenario return)")
    args = p.parse_args(argv)
    try:
        points = [parse_point(t) for t in args.points]
    except ValueError as err:
        p.error(str(err))
    rows = curve_rows(points)
    save_csv(args.out + ".csv", rows)
    table = ["| variant | iteration | return (mean ± std over episodes) | falls |", "| --- | ---: | --- | ---: |"]
    table += [f"| {r['variant']} | {r['iteration']} | {r['return']:.2f} ± {r['return_episode_std']:.2f} | "
              f"{r['falls']} of {r['episodes']} |" for r in rows]
    atomic_write_text(args.out + ".md", "\n".join(table) + "\n")
    plt = pyplot()
    fig, ax = plt.subplots(figsize=(6.4, 4.0))
    for variant in dict.fromkeys(r["variant"] for r in rows):
        mine = [r for r in rows if r["variant"] == variant]
        ax.plot([r["iteration"] for r in mine], [r["return"] for r in mine], marker="o", label=variant)
    ax.set_xlabel("iteration")
    ax.set_ylabel("evaluation return (policy mean)")
    ax.legend(fontsize=8)
    save_figure(fig, args.out + ".png")
    print("\n".join(table))
    print(f"wrote {args.out}.csv, .png and .md")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
