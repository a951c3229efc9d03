"""Training throughput from runs' ``progress.csv`` (issue 19): each run alone, and groups of runs side by side.

A run alone (``--alone NAME=CSV``): mean +- std over its iterations after the first ``--skip`` (warm-up) of the
env-steps/s and of the collection and learning seconds per iteration, and the env-steps/s its collection alone
would make. A group side by side (``--group NAME=CSV,CSV,...``): each run's mean env-steps/s over its iterations
after the first ``--group-skip``, less its last (the runs that are still training then have the card alone), and
their sum, the card's total. With ``--baseline NAME`` each group's total is also given as a ratio of that run alone.

A CSV may carry ``@FIRST:LAST`` (iterations, both included) to take one call's part of a run resumed across calls.

Usage: python tools/experiments/throughput_summary.py OUT.json --card "NVIDIA H200, ..." [--note TEXT]
           --alone 16384_fused=PATH ... --group s2_5runs=PATH@488:732,PATH@494:742,... [--baseline 4096_base]
           [--skip 3] [--group-skip 5]
"""

from __future__ import annotations

import argparse
import statistics
import sys

from hfplp_newton.io import atomic_write_json
from hfplp_newton.rl.logging import read_progress
from hfplp_newton.tools.cli import parse_named_value

__all__ = ["alone_summary", "group_summary", "main", "read_part"]


def read_part(spec: str) -> list[dict[str, float]]:
    """The rows of ``PATH`` or of ``PATH@FIRST:LAST`` (iterations FIRST to LAST, both included)."""
    path, sep, span = spec.partition("@")
    rows = read_progress(path)
    if not sep:
        return rows
    first, colon, last = span.partition(":")
    try:
        lo, hi = int(first), int(last)
    except ValueError:
        raise ValueError(f"expected PATH@FIRST:LAST with integer iterations, got {spec!r}") from None
    if not colon or lo > hi:
        raise ValueError(f"expected PATH@FIRST:LAST with FIRST <= LAST, got {spec!r}")
    part = [r for r in rows if lo <= r["iteration"] <= hi]
    if not part:
        raise ValueError(f"no iteration of {path} lies in {lo}:{hi}")
    return part


def _mean_std(values: list[float]) -> tuple[float, float]:
    return statistics.fmean(values), (statistics.stdev(values) if len(values) > 1 else 0.0)


def alone_summary(rows: list[dict[str, float]], skip: int) -> dict:
    """Per-iteration figures of one run alone on the card, its first ``skip`` iterations left out."""
    used = rows[skip:]
    if len(used) < 2:
        raise ValueError(f"a run alone needs at least {skip + 2} iterations, got {len(rows)}")
    steps, steps_std = _mean_std([r["steps_per_s"] for r in used])
    collection, collection_std = _mean_std([r["collection_time_s"] for r in used])
    learning, learning_std = _mean_std([r["learning_time_s"] for r in used])
    per_iteration = steps * (collection + learning)  # env steps an iteration collects
    return {
        "iterations": [int(used[0]["iteration"]), int(used[-1]["iteration"])],
        "steps_per_s": round(steps), "steps_per_s_std": round(steps_std),
        "collection_s": round(collection, 4), "collection_s_std": round(collection_std, 4),
        "learning_s": round(learning, 4), "learning_s_std": round(learning_std, 4),
        "collection_alone_steps_per_s": round(per_iteration / collection),
        "steps_per_s_per_iteration": [r["steps_per_s"] for r in used],
    }


def group_summary(runs: list[list[dict[str, float]]], skip: int) -> dict:
    """Each run's mean env-steps/s side by side (first ``skip`` iterations and the last left out) and their sum."""
    per_run = []
    for rows in runs:
        used = rows[skip:-1]
        if not used:
            raise ValueError(f"a run side by side needs at least {skip + 2} iterations, got {len(rows)}")
        per_run.append({
            "iterations": [int(used[0]["iteration"]), int(used[-1]["iteration"])],
            "steps_per_s": round(statistics.fmean(r["steps_per_s"] for r in used)),
            "collection_s": round(statistics.fmean(r["collection_time_s"] for r in used), 4),
            "learning_s": round(statistics.fmean(r["learning_time_s"] for r in used), 4),
        })
    return {"runs": len(per_run), "per_run": per_run, "total_steps_per_s": sum(r["steps_per_s"] for r in per_run)}


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("out", help="the JSON to write")
    p.add_argument("--card", required=True, help="the card that ran them (and whether it was alone)")
    p.add_argument("--note", default="", help="the commands, the commit")
    p.add_argument("--alone", action="append", default=[], metavar="NAME=CSV[@FIRST:LAST]")
    p.add_argument("--group", action="append", default=[], metavar="NAME=CSV[@FIRST:LAST],CSV...")
    p.add_argument("--baseline", help="the --alone NAME each group's total is a ratio of")
    p.add_argument("--skip", type=int, default=3, help="warm-up iterations left out of a run alone")
    p.add_argument("--group-skip", type=int, default=5, help="warm-up iterations left out of a run side by side")
    args = p.parse_args(argv)
    if not args.alone and not args.group:
        p.error("give at least one --alone or --group")
    try:
        alone = {name: alone_summary(read_part(spec), args.skip)
                 for name, spec in map(parse_named_value, args.alone)}
        groups = {name: group_summary([read_part(s) for s in specs.split(",") if s], args.group_skip)
                  for name, specs in map(parse_named_value, args.group)}
    except (OSError, KeyError, ValueError) as e:
        p.error(str(e))
    if args.baseline is not None:
        if args.baseline not in alone:
            p.error(f"--baseline {args.baseline!r} is none of the --alone names {sorted(alone)}")
        for group in groups.values():
            group["ratio_to_" + args.baseline] = round(group["total_steps_per_s"] / alone[args.baseline]["steps_per_s"], 3)
    for name, a in alone.items():
        print(f"{name:>24}: {a['steps_per_s']:,} +- {a['steps_per_s_std']:,} env-steps/s  collection "
              f"{a['collection_s']:.3f} s  learning {a['learning_s']:.3f} +- {a['learning_s_std']:.3f} s")
    for name, g in groups.items():
        ratio = "".join(f"  ({k} {v})" for k, v in g.items() if k.startswith("ratio_to_"))
        print(f"{name:>24}: {g['runs']} runs, total {g['total_steps_per_s']:,} env-steps/s{ratio}")
    atomic_write_json(args.out, {"card": args.card, "note": args.note, "skip": args.skip,
                                 "group_skip": args.group_skip, "alone": alone, "groups": groups})
    return 0


if __name__ == "__main__":
    sys.exit(main())
