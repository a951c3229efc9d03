"""What each difference between the shipped Menagerie Go2 and the training scene costs a policy's walk: the sim2sim
walk at v_x = 1 m/s on the shipped MJCF and on variants of it (``mjcf_variants.py``) that set one of its parameters,
or several, to the training scene's value. A parameter whose variant walks much better than ``shipped`` is one the
policy does not transfer across; ``scene contacts`` at the shipped damping against ``no damping`` tells the foot
contacts' share of the loss from the joints'.

Usage: python tools/experiments/sim2sim_attribution.py [--mjcfs LABEL,...] [--seconds 10] OUT_CSV NAME=RUN [NAME=RUN ...]
       python tools/experiments/sim2sim_attribution.py --from-csv OUT_CSV
(RUN: a run folder, its newest checkpoint, or a checkpoint.) Prints a Markdown table (per arm ``<arm>_s<seed>``: mean
± std over its seeds of the walk error, and the mean speed, on each MJCF) and writes every walk to OUT_CSV.
"""

from __future__ import annotations

import argparse
import os
import sys

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from mjcf_variants import LABELS_HELP, label_order, parse_labels  # noqa: E402
from push_margin import export_policy, mjcf_paths, run_each, seed_groups  # noqa: E402
from walk_vs_damping import parse_walk_arguments, sim2sim_walk  # noqa: E402

__all__ = ["DEFAULT_LABELS", "attribution_rows", "tables"]

DEFAULT_LABELS = ("shipped", "no friction loss", "scene feet", "scene foot solimp", "scene cone", "scene contacts",
                  "no damping", "ideal joints+scene contacts")
"""One parameter at a time, the contacts together, the joints, and all of them (the MJCF nearest the training scene)."""


def attribution_rows(name: str, run: str, mjcfs: dict[str, str], seconds: float, tmp: str) -> list[dict]:
    """The sim2sim walks of ``run`` at v_x = 1 m/s on each MJCF of ``mjcfs`` (label -> path), a row each."""
    exported, spec, policy = export_policy(run, os.path.join(tmp, name))
    return [{"policy": name, "mjcf": label, **sim2sim_walk(exported, spec, policy, mjcf, seconds)} for label, mjcf in mjcfs.items()]


def tables(rows: list[dict]) -> str:
    """Markdown: per arm (its seeds' mean ± std; a policy not named ``<arm>_s<seed>`` is an arm of its own) and MJCF
    label, the walk error with the falls summed, and the mean speed; ``-``: not every seed walked that MJCF."""
    from hfplp_newton.evaluation.common import mean_std

    labels = sorted(dict.fromkeys(r["mjcf"] for r in rows), key=label_order)
    groups = seed_groups(list(dict.fromkeys(r["policy"] for r in rows)))
    lines = ["| MJCF | " + " | ".join(f"{arm} ({len(m)}): error [m/s] | speed [m/s]" for arm, m in groups.items()) + " |",
             "| --- " * (2 * len(groups) + 1) + "|"]
    for label in labels:
        cells = []
        for members in groups.values():
            at = [r for r in rows if r["mjcf"] == label and r["policy"] in members]
            if len(at) < len(members):
                cells += ["-", "-"]
                continue
            mean, std = mean_std([float(r["vel_tracking_error_mps"]) for r in at])
            falls = sum(int(r["falls"]) for r in at)
            cells += [f"{mean:.3f} ± {std:.3f}" + (f" ({falls} fell)" if falls else ""),
                      "{:.2f} ± {:.2f}".format(*mean_std([float(r["speed_mps"]) for r in at]))]
        lines.append(f"| {label} | " + " | ".join(cells) + " |")
    return "\n".join(lines)


def main(argv: list[str]) -> int:
    p = argparse.ArgumentParser(prog="sim2sim_attribution.py", description=__doc__,
                                formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--mjcfs", default=",".join(DEFAULT_LABELS),
                   help=f"comma-separated MJCF labels, of: {LABELS_HELP} (default: %(default)s)")
    args, code = parse_walk_arguments(p, argv, tables)
    if args is None:
        return code
    try:
        labels = parse_labels(args.mjcfs)
    except ValueError as err:
        p.error(str(err))
    return run_each("sim2sim_attribution.py", args, lambda tmp: mjcf_paths(labels, tmp),
                    lambda name, run, mjcfs, tmp: attribution_rows(name, run, mjcfs, args.seconds, tmp), tables)

if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
