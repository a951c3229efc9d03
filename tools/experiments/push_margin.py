"""How hard a push each policy takes: the sim2sim push sweep on the shipped Menagerie Go2 and on the same
MJCF with ideal joints (joint damping and friction loss at 0, as in the training scene), so a fall can be
told apart from the shipped MJCF's joints.

Each run (a run folder or checkpoint) is exported and driven through the deploy loop in CPU MuJoCo
(``hfplp-sim2sim --sweep push``: a lateral 0-100 N on the base for 1 s while walking at 0.5 m/s; MuJoCo is
deterministic, so one trial per value). The margin is the largest push below which none falls.

Usage: python tools/experiments/push_margin.py OUT_CSV NAME=RUN [NAME=RUN ...]
Prints a Markdown table (margin per MJCF, and the pushes that felled it) and writes every row to OUT_CSV.
"""

from __future__ import annotations

import os
import sys
import tempfile

__all__ = ["ideal_joints_mjcf", "margin", "push_rows"]

MJCFS = ("shipped", "ideal joints")


def ideal_joints_mjcf(path: str, out: str) -> str:
    """Write the MJCF at ``path`` with every joint's damping and friction loss at 0 to ``out``."""
    import mujoco

    spec = mujoco.MjSpec.from_file(path)  # each joint holds its default class's values
    for joint in spec.joints:
        joint.damping, joint.frictionloss = [0.0, 0.0, 0.0], 0.0
    with open(out, "w") as f:
        f.write(spec.to_xml())
    return out


def margin(rows: list[dict]) -> float:
    """The largest push [N] of ``rows`` (one sweep, any order) with no fall at it or below."""
    held = 0.0
    for r in sorted(rows, key=lambda r: float(r["value"])):
        if int(r["fell"]):
            break
        held = float(r["value"])
    return held


def push_rows(name: str, run: str, mjcfs: dict[str, str], tmp: str) -> list[dict]:
    """The push sweep of ``run`` on each MJCF of ``mjcfs`` (label -> path), one row per push."""
    from hfplp_newton.deploy import DeploySpec, load_exported_policy
    from hfplp_newton.tools.export import export
    from hfplp_newton.tools.sim2sim import parse_args, run_sweep

    exported = os.path.join(tmp, name)
    export(run, exported, ["jit"])
    spec = DeploySpec.load(os.path.join(exported, "deploy.json"))
    policy = load_exported_policy(os.path.join(exported, "policy.pt"))
    rows = []
    for label, mjcf in mjcfs.items():
        args = parse_args([exported, "--mjcf", mjcf])
        rows += [{"policy": name, "mjcf": label, **r} for r in run_sweep(args, "push", spec, policy)]
    return rows


def main(argv: list[str]) -> int:
    from hfplp_newton.evaluation.common import save_csv
    from hfplp_newton.tools.cli import parse_named_value
    from hfplp_newton.tools.sim2sim import DEFAULT_MJCF

    if len(argv) < 2:
        print(__doc__, file=sys.stderr)
        return 2
    out, specs = argv[0], argv[1:]
    runs = {}
    for spec in specs:
        form = "NAME=RUN with an existing run folder or checkpoint"
        try:
            name, run = parse_named_value(spec, form)
            if not os.path.exists(run):
                raise ValueError(f"expected {form}, got {spec!r}")
        except ValueError as err:
            print(f"push_margin.py: error: {err}", file=sys.stderr)
            return 2
        runs[name] = run
    rows = []
    with tempfile.TemporaryDirectory() as tmp:
        mjcfs = {"shipped": DEFAULT_MJCF, "ideal joints": ideal_joints_mjcf(DEFAULT_MJCF, os.path.join(tmp, "go2_ideal.xml"))}
        for name, run in runs.items():
            rows += push_rows(name, run, mjcfs, tmp)
            print(f"[push-margin] {name}: done", flush=True)
    save_csv(out, rows)
    print("| policy | " + " | ".join(f"margin, {m} [N] (falls at)" for m in MJCFS) + " |")
    print("| --- " * (len(MJCFS) + 1) + "|")
    for name in runs:
        cells = []
        for label in MJCFS:
            mine = [r for r in rows if r["policy"] == name and r["mjcf"] == label]
            falls = [f"{float(r['value']):g}" for r in mine if int(r["fell"])]
            cells.append(f"{margin(mine):g} ({', '.join(falls) or 'none'})")
        print(f"| {name} | " + " | ".join(cells) + " |")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
