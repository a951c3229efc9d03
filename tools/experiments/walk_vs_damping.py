"""How fast each policy walks against the joint damping it meets: the sim2sim walk at v_x = 1 m/s on the shipped
Menagerie Go2 with every leg joint's damping set to D N·m·s/rad (friction loss and contacts as shipped), and the
own sim's walk test (``hfplp-play --walk-test``: flat, nominal, no forces) of the same checkpoint at damping D, so
that a walk error on the shipped MJCF can be told apart into what the damping does in either simulator and what
the transfer adds. The sim2sim rows also give the mean speed over the run (distance / seconds, start included),
which says whether an error is an overshoot or a deficit.

Usage: python tools/experiments/walk_vs_damping.py [--damping 0,1,2,3,4] [--own 0,2,4] [--seconds 10]   ('': none)
           OUT_CSV NAME=RUN [NAME=RUN ...]          (RUN: a run folder, its newest checkpoint, or a checkpoint)
       python tools/experiments/walk_vs_damping.py --from-csv OUT_CSV
Prints a Markdown table per simulator (per arm ``<arm>_s<seed>``: mean ± std over its seeds) and writes every
rollout to OUT_CSV.
"""

from __future__ import annotations

import argparse
import math
import os
import shutil
import sys
import tempfile

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from mjcf_variants import damping_value, variant_mjcf  # noqa: E402
from push_margin import export_policy, parse_run_arguments, run_each, seed_groups  # noqa: E402

__all__ = ["parse_dampings", "parse_walk_arguments", "sim2sim_walk", "tables", "walk_rows"]

SIMS = ("own", "sim2sim")
"""Row ``sim`` values: the own sim's walk test and the MuJoCo deploy loop."""


def parse_dampings(text: str, option: str) -> list[float]:
    """``"0,2,4"`` -> ``[0.0, 2.0, 4.0]``; raises ValueError naming ``option`` and the bad item."""
    values = []
    for item in (t.strip() for t in text.split(",")):
        value = damping_value(item)
        if value is None:
            raise ValueError(f"{option} takes comma-separated joint dampings >= 0 [N·m·s/rad], got {item!r} in {text!r}")
        values.append(value)
    return list(dict.fromkeys(values))


def _run_folder_of(run: str, tmp: str) -> str:
    """A run folder holding only the checkpoint to test (the walk test runs every checkpoint of a folder)."""
    from hfplp_newton.rl.runner import list_checkpoints

    folder, ckpt = (os.path.dirname(run), run) if os.path.isfile(run) else (run, list_checkpoints(run)[-1][1])
    out = tempfile.mkdtemp(dir=tmp)
    for name in ("config.json", "progress.csv"):
        shutil.copy(os.path.join(folder, name), out)
    os.symlink(os.path.abspath(ckpt), os.path.join(out, os.path.basename(ckpt)))
    base = os.path.join(folder, "base")
    if os.path.isdir(base):  # a DAAC run names its frozen base relative to its folder
        os.symlink(os.path.abspath(base), os.path.join(out, "base"))
    return out


def sim2sim_walk(exported: str, spec, policy, mjcf: str, seconds: float) -> dict:
    """One sim2sim walk at v_x = 1 m/s on ``mjcf``: its ``vel_tracking_error_mps``, ``falls`` (0/1) and mean
    ``speed_mps`` (distance / seconds, start included)."""
    from hfplp_newton.tools import sim2sim

    args = sim2sim.parse_args([exported, "--mjcf", mjcf, "--command", "1", "0", "0", "--seconds", str(seconds)])
    r = sim2sim.run_scenario(args, "walk", spec, policy)
    return {"vel_tracking_error_mps": r["vel_tracking_error_mps"], "falls": int(r["fell"]), "speed_mps": r["distance_m"] / seconds}


def walk_rows(name: str, run: str, mjcfs: dict[float, str], own_dampings: list[float], seconds: float,
              tmp: str) -> list[dict]:
    """The walks of ``run`` at v_x = 1 m/s: one ``sim2sim`` row per damping of ``mjcfs`` (damping -> its MJCF) and
    one ``own`` row per damping of ``own_dampings``."""
    from hfplp_newton.tools import play

    rows = []
    exported, spec, policy = export_policy(run, os.path.join(tmp, name)) if mjcfs else (None, None, None)
    for d, mjcf in mjcfs.items():
        rows.append({"policy": name, "sim": "sim2sim", "damping": d, **sim2sim_walk(exported, spec, policy, mjcf, seconds)})
    folder = _run_folder_of(run, tmp) if own_dampings else None
    for d in own_dampings:
        args = play.parse_args([folder, "--walk-test", os.path.join(tmp, "walk.csv"), "--num-envs", "16",
                                "--seconds", str(seconds), "--set", f"env.domain_rand.joint_damping=[{d},{d}]"])
        r = play.walk_test(args)[-1]
        rows.append({"policy": name, "sim": "own", "damping": d, "vel_tracking_error_mps": r["vel_tracking_error_mps"],
                     "falls": int(r["falls"]), "speed_mps": r["speed_mps"]})
    return rows


def _has_speed(row: dict) -> bool:
    """Whether ``row`` holds a speed: the own sim's rows of tables written before its walk test gave one have none."""
    return str(row.get("speed_mps", "")) not in ("", "nan")


def tables(rows: list[dict]) -> str:
    """Markdown: per simulator, each arm's walk error (mean ± std over its seeds, the falls summed) at each
    damping, and its mean speed; a policy not named ``<arm>_s<seed>`` is an arm of its own. An arm
    appears only in the simulators it ran in; ``-``: not every seed ran that damping (or, for a speed, gave one)."""
    from hfplp_newton.evaluation.common import mean_std

    out = []
    names = list(dict.fromkeys(r["policy"] for r in rows))
    groups = seed_groups(names)
    for sim in SIMS:
        mine = [r for r in rows if r["sim"] == sim]
        dampings = sorted({float(r["damping"]) for r in mine})
        if not dampings:
            continue
        with_speed = any(_has_speed(r) for r in mine)
        head = [f"error, damping {d:g} [m/s]" for d in dampings]
        if with_speed:
            head += [f"speed, damping {d:g} [m/s]" for d in dampings]
        out += [f"{sim}: walk at v_x = 1 m/s", "", "| arm (seeds) | " + " | ".join(head) + " |", "| --- " * (len(head) + 1) + "|"]
        for arm, members in groups.items():
            if not any(r["policy"] in members for r in mine):
                continue
            cells, speeds = [], []
            for d in dampings:
                at = [r for r in mine if r["policy"] in members and float(r["damping"]) == d]
                if len(at) < len(members):
                    cells.append("-")
                    speeds.append("-")
                    continue
                mean, std = mean_std([float(r["vel_tracking_error_mps"]) for r in at])
                falls = sum(int(r["falls"]) for r in at)
                cells.append(f"{mean:.3f} ± {std:.3f}" + (f" ({falls} fell)" if falls else ""))
                speeds.append("{:.2f} ± {:.2f}".format(*mean_std([float(r["speed_mps"]) for r in at]))
                              if all(_has_speed(r) for r in at) else "-")
            out.append(f"| {arm} ({len(members)}) | " + " | ".join(cells + (speeds if with_speed else [])) + " |")
        out.append("")
    return "\n".join(out)


def parse_walk_arguments(parser: argparse.ArgumentParser, argv: list[str], make_tables):
    """``parse_run_arguments`` with ``--seconds`` (each walk's length, above 1 s, else a parser error) added."""
    parser.add_argument("--seconds", type=float, default=10.0, help="length of each walk [s] (default: %(default)s)")
    args, code = parse_run_arguments(parser, argv, make_tables)
    if args is not None and not (math.isfinite(args.seconds) and args.seconds > 1.0):
        parser.error(f"--seconds must be above 1 s, got {args.seconds}")
    return args, code


def main(argv: list[str]) -> int:
    from hfplp_newton.tools.sim2sim import DEFAULT_MJCF

    p = argparse.ArgumentParser(prog="walk_vs_damping.py", description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--damping", default="0,1,2,3,4", help="sim2sim joint dampings [N·m·s/rad], '' for none (default: %(default)s)")
    p.add_argument("--own", default="0,2,4", help="own-sim joint dampings [N·m·s/rad], '' for none (default: %(default)s)")
    args, code = parse_walk_arguments(p, argv, tables)
    if args is None:
        return code
    try:
        sim2sim_dampings = parse_dampings(args.damping, "--damping") if args.damping.strip() else []
        own_dampings = parse_dampings(args.own, "--own") if args.own.strip() else []
    except ValueError as err:
        p.error(str(err))
    return run_each("walk_vs_damping.py", args, lambda tmp: {
        d: variant_mjcf(DEFAULT_MJCF, os.path.join(tmp, f"go2_damping_{d:g}.xml"), f"damping {d!r}") for d in sim2sim_dampings},
        lambda name, run, mjcfs, tmp: walk_rows(name, run, mjcfs, own_dampings, args.seconds, tmp), tables)

if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
