"""Where the stance error sits, per joint type: a Markdown table of joint reports (hfplp-play --joint-report),
mean +- std over each policy's seeds.

Each column of the table is one field of the report's all-legs rows of a phase (default stance), per
joint type (hip, thigh, calf) and for all joints: rms(q_ref - q), its stride-locked part and residual,
the tau_ff share and the velocity lead (lead_s, with its R^2).

Usage: python tools/experiments/joint_report_table.py NAME=report.csv[,report2.csv...] ... [--phase stance] [--csv OUT]
"""

from __future__ import annotations

import argparse
import math
import sys

from hfplp_newton.evaluation.seeds import seed_mean_std
from hfplp_newton.io import read_csv_rows
from hfplp_newton.tools.cli import parse_named

FIELDS = (
    ("rms_q_err_rad", "rms [rad]", "{:.3f}"),
    ("phase_locked_rms_rad", "stride-locked [rad]", "{:.3f}"),
    ("residual_rms_rad", "residual [rad]", "{:.3f}"),
    ("tau_ff_share", "tau_ff share", "{:.1%}"),
    ("lead_s", "lead [s]", "{:.3f}"),
    ("lead_r2", "lead R^2", "{:.2f}"),
)


def _read(path: str) -> list[dict[str, str]]:
    return read_csv_rows(path, ("leg", "joint", "phase", *(k for k, _, _ in FIELDS)),
                         hint="a joint report with per joint type rows: hfplp-play --joint-report")


def table(groups: dict[str, list[str]], phase: str = "stance") -> list[dict]:
    """Per policy and joint type, each field's mean and std over the policy's reports.

    Raises:
        ValueError: If the reports of a policy name different joint types, or lack the columns.
    """
    out = []
    for name, paths in groups.items():
        reports = [[r for r in _read(p) if r["leg"] == "all" and r["phase"] == phase] for p in paths]
        joints = [r["joint"] for r in reports[0]]
        if any([r["joint"] for r in rep] != joints for rep in reports):
            raise ValueError(f"the reports of {name} name different joint types: {paths}")
        for k, joint in enumerate(joints):
            out.append({"policy": name, "joint": joint, "seeds": len(paths),
                        **seed_mean_std([rep[k] for rep in reports], (f for f, _, _ in FIELDS))})
    return out


def markdown(rows: list[dict]) -> str:
    def cell(row, field, fmt):
        m, s = row[f"{field}_mean"], row[f"{field}_std"]
        if math.isnan(m):
            return "-"
        return fmt.format(m) if row["seeds"] == 1 else f"{fmt.format(m)} ± {fmt.format(s)}"

    lines = ["| policy | joints | " + " | ".join(label for _, label, _ in FIELDS) + " |",
             "| --- | --- | " + " | ".join("---" for _ in FIELDS) + " |"]
    for r in rows:
        lines.append(f"| {r['policy']} ({r['seeds']}) | {r['joint']} | " + " | ".join(cell(r, f, fmt) for f, _, fmt in FIELDS) + " |")
    return "\n".join(lines)


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("groups", nargs="+", metavar="NAME=CSV[,CSV...]")
    p.add_argument("--phase", choices=("stance", "swing"), default="stance")
    p.add_argument("--csv", default=None, help="also write the table's numbers to this CSV")
    args = p.parse_args(argv)
    groups: dict[str, list[str]] = {}
    for g in args.groups:
        try:
            name, paths = parse_named(g, "NAME=CSV[,CSV...]")
        except ValueError as err:
            print(f"joint_report_table.py: error: {err}", file=sys.stderr)
            return 2
        groups[name] = paths
    try:
        rows = table(groups, args.phase)
    except (OSError, ValueError) as err:
        print(f"joint_report_table.py: error: {err}", file=sys.stderr)
        return 2
    print(markdown(rows))
    if args.csv:
        from hfplp_newton.evaluation.common import save_csv

        save_csv(args.csv, rows)
    return 0


if __name__ == "__main__":
    sys.exit(main())
