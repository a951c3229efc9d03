"""How hard a push each policy takes: the sim2sim push sweep on the shipped Menagerie Go2 and on the same
MJCF with ideal joints (joint damping and friction loss at 0, as in the training scene), so a fall can be
told apart from the shipped MJCF's joints; ``--mjcfs`` takes any labels of ``mjcf_variants.py`` (only its damping,
or only its friction loss, at 0; ``damping D``: every leg joint's damping at D N·m·s/rad; the training scene's
foot contacts or friction cone), so that falls can be read against each difference from the training scene.

Each run (a run folder or checkpoint) is exported and driven through the deploy loop in CPU MuJoCo
(``hfplp-sim2sim --sweep push``: a lateral push on the base for 1 s while walking at 0.5 m/s, 0-100 N).
MuJoCo is deterministic, so a trial is one push start and one side: ``--trials K`` pushes from both sides at
K starts 0.1 s apart from 3 s (``--push-trials``: over a trot's two stances, as the stance a push meets decides
what it does), 2K trials per push. The margin is the largest push at and below which no trial falls; ``--trials 1``
is the single push from the left at 3 s.

Usage: python tools/experiments/push_margin.py [--trials K] [--mjcfs LABEL,...] OUT_CSV NAME=RUN [NAME=RUN ...]
       python tools/experiments/push_margin.py --from-csv OUT_CSV     (the tables again, from the trials)
Prints a Markdown table (per MJCF: the margin, the pushes that felled it with their fall counts, and the falls
over the whole sweep) and writes every trial to OUT_CSV.
"""

from __future__ import annotations

import argparse
import os
import sys
import tempfile

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from mjcf_variants import LABELS_HELP, label_order, parse_labels, variant_mjcf  # noqa: E402

__all__ = ["export_policy", "falls_per_push", "margin", "mjcf_paths", "parse_run_arguments", "parse_runs", "push_rows", "run_each",
           "seed_groups", "tables"]

DEFAULT_MJCFS = ("shipped", "ideal joints")


def mjcf_paths(labels: list[str], tmp: str) -> dict[str, str]:
    """Label -> the path of its MJCF (``mjcf_variants``), written under ``tmp``; ``shipped`` is the shipped file."""
    from hfplp_newton.tools.sim2sim import DEFAULT_MJCF

    return {m: DEFAULT_MJCF if m == "shipped" else
            variant_mjcf(DEFAULT_MJCF, os.path.join(tmp, f"go2_{i}.xml"), m) for i, m in enumerate(labels)}


def falls_per_push(rows: list[dict]) -> dict[float, tuple[int, int]]:
    """Push [N] -> (falls, trials) over ``rows`` (one policy on one MJCF, any order)."""
    counts: dict[float, tuple[int, int]] = {}
    for r in rows:
        falls, trials = counts.get(float(r["value"]), (0, 0))
        counts[float(r["value"])] = (falls + int(r["fell"]), trials + 1)
    return dict(sorted(counts.items()))


def margin(rows: list[dict]) -> float:
    """The largest push [N] of ``rows`` (one sweep, any order, any trials per push) at and below which no
    trial fell."""
    held = 0.0
    for value, (falls, _) in falls_per_push(rows).items():
        if falls:
            break
        held = value
    return held


def export_policy(run: str, exported: str):
    """Export ``run`` (a run folder or checkpoint) to the folder ``exported`` (TorchScript) and load it: returns
    ``(exported, its DeploySpec, the policy)``."""
    from hfplp_newton.deploy import DeploySpec, load_exported_policy
    from hfplp_newton.tools.export import export

    export(run, exported, ["jit"])
    return exported, DeploySpec.load(os.path.join(exported, "deploy.json")), load_exported_policy(os.path.join(exported, "policy.pt"))


def push_rows(name: str, run: str, mjcfs: dict[str, str], tmp: str, trials: int = 1) -> list[dict]:
    """The push sweep of ``run`` on each MJCF of ``mjcfs`` (label -> path): one row per push and trial
    (``hfplp-sim2sim --sweep push --push-trials trials``)."""
    from hfplp_newton.tools.sim2sim import parse_args, run_sweep

    exported, spec, policy = export_policy(run, os.path.join(tmp, name))
    rows = []
    for label, mjcf in mjcfs.items():
        args = parse_args([exported, "--mjcf", mjcf, "--push-trials", str(trials)])
        rows += [{"policy": name, "mjcf": label, **r} for r in run_sweep(args, "push", spec, policy)]
    return rows


def seed_groups(names: list[str]) -> dict[str, list[str]]:
    """Arm -> its policies, in order: ``<arm>_s<seed>`` names group by arm; any other name is an arm of its own."""
    import re

    arms: dict[str, list[str]] = {}
    for name in names:
        match = re.fullmatch(r"(.+)_s\d+", name)
        arms.setdefault(match.group(1) if match else name, []).append(name)
    return arms


def parse_runs(specs: list[str]) -> dict[str, str]:
    """``NAME=RUN`` arguments -> {name: run}; raises ValueError naming the first one without a name or an
    existing run folder or checkpoint."""
    from hfplp_newton.tools.cli import parse_named_value

    form = "NAME=RUN with an existing run folder or checkpoint"
    runs = {}
    for spec in specs:
        name, run = parse_named_value(spec, form)
        if not os.path.exists(run):
            raise ValueError(f"expected {form}, got {spec!r}")
        runs[name] = run
    return runs


def run_each(prog: str, args, mjcfs_of, rows_of, make_tables) -> int:
    """The end of every NAME=RUN sweep tool's ``main``: ``args.specs`` parsed into runs (a bad one: exit 2 with one
    error line naming it), then in one temporary folder ``mjcfs_of(tmp)`` (label -> MJCF path) and each run's
    ``rows_of(name, run, mjcfs, tmp)``, saved to ``args.out``, with ``make_tables`` of them printed. Returns 0."""
    from hfplp_newton.evaluation.common import save_csv

    try:
        runs = parse_runs(args.specs)
    except ValueError as err:
        print(f"{prog}: error: {err}", file=sys.stderr)
        return 2
    rows = []
    with tempfile.TemporaryDirectory() as tmp:
        mjcfs = mjcfs_of(tmp)
        for name, run in runs.items():
            rows += rows_of(name, run, mjcfs, tmp)
            print(f"[{prog.removesuffix('.py').replace('_', '-')}] {name}: done", flush=True)
    save_csv(args.out, rows)
    print(make_tables(rows))
    return 0


def tables(rows: list[dict]) -> str:
    """Markdown: per policy and MJCF, the margin, the pushes that felled it (falls/trials) and the falls over
    the sweep; then, where policies are named ``<arm>_s<seed>``, each arm's mean ± std over its seeds."""
    from hfplp_newton.evaluation.common import mean_std

    names = list(dict.fromkeys(r["policy"] for r in rows))
    labels = sorted(dict.fromkeys(r["mjcf"] for r in rows), key=label_order)
    per = {(n, m): [r for r in rows if r["policy"] == n and r["mjcf"] == m] for n in names for m in labels}
    lines = ["| policy | " + " | ".join(f"margin, {m} [N] (falls at) | falls, {m}" for m in labels) + " |",
             "| --- " * (2 * len(labels) + 1) + "|"]
    for name in names:
        cells = []
        for label in labels:
            if not per[name, label]:
                cells += ["-", "-"]
                continue
            counts = falls_per_push(per[name, label])
            falls = [f"{v:g}" + (f": {f}/{n}" if n > 1 else "") for v, (f, n) in counts.items() if f]
            cells += [f"{margin(per[name, label]):g} ({', '.join(falls) or 'none'})",
                      f"{sum(f for f, _ in counts.values())}/{len(per[name, label])}"]
        lines.append(f"| {name} | " + " | ".join(cells) + " |")
    arms = {arm: members for arm, members in seed_groups(names).items() if members != [arm]}
    if arms:
        lines += ["", "| arm (seeds) | " + " | ".join(f"falls, {m} | margin, {m} [N]" for m in labels) + " |",
                  "| --- " * (2 * len(labels) + 1) + "|"]
        for arm, members in arms.items():
            cells = []
            for label in labels:
                if not all(per[n, label] for n in members):
                    cells += ["-", "-"]
                    continue
                falls = [sum(int(r["fell"]) for r in per[n, label]) for n in members]
                trials = {len(per[n, label]) for n in members}
                mean, std = mean_std(falls)
                cells += [f"{mean:.1f} ± {std:.1f} of {'/'.join(map(str, sorted(trials)))} ({', '.join(map(str, falls))})",
                          ", ".join(f"{margin(per[n, label]):g}" for n in members)]
            lines.append(f"| {arm} ({len(members)}) | " + " | ".join(cells) + " |")
    return "\n".join(lines)


def parse_run_arguments(parser: argparse.ArgumentParser, argv: list[str], make_tables):
    """Parse ``argv`` with the arguments every NAME=RUN sweep tool takes added (``--from-csv``, ``OUT_CSV``, the
    ``NAME=RUN`` runs). Returns ``(args, None)``, or ``(None, exit code)`` once ``--from-csv`` has printed
    ``make_tables`` of OUT_CSV's rows (2, with one error line, if it is missing)."""
    from hfplp_newton.io import read_csv_rows

    parser.add_argument("--from-csv", action="store_true", help="print the tables of OUT_CSV, an earlier run's, and exit")
    parser.add_argument("out", metavar="OUT_CSV")
    parser.add_argument("specs", nargs="*", metavar="NAME=RUN")
    args = parser.parse_args(argv)
    if args.from_csv:
        try:
            print(make_tables(read_csv_rows(args.out)))
        except FileNotFoundError as err:
            print(f"{parser.prog}: error: {err}", file=sys.stderr)
            return None, 2
        return None, 0
    if not args.specs:
        parser.error("give at least one NAME=RUN (or --from-csv)")
    return args, None


def main(argv: list[str]) -> int:
    from hfplp_newton.tools.sim2sim import MAX_PUSH_TRIALS

    p = argparse.ArgumentParser(prog="push_margin.py", description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--trials", type=int, default=1, help=f"push starts per push, 1-{MAX_PUSH_TRIALS} (above 1: both sides)")
    p.add_argument("--mjcfs", default=",".join(DEFAULT_MJCFS),
                   help=f"comma-separated MJCF labels, of: {LABELS_HELP} (default: %(default)s)")
    args, code = parse_run_arguments(p, argv, tables)
    if args is None:
        return code
    if not 1 <= args.trials <= MAX_PUSH_TRIALS:
        p.error(f"--trials must be 1..{MAX_PUSH_TRIALS}, got {args.trials}")
    try:
        labels = parse_labels(args.mjcfs)
    except ValueError as err:
        p.error(str(err))
    return run_each("push_margin.py", args, lambda tmp: mjcf_paths(labels, tmp),
                    lambda name, run, mjcfs, tmp: push_rows(name, run, mjcfs, tmp, args.trials), tables)

if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
