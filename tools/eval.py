"""Run the paper's experiments on trained policies; each writes CSV + PNG, all together a Markdown report.

Policies are named by the paper's variants (or DreamWaQ and HFPLP for the stage-1 policies):
    hfplp-eval --policy "HFPLP-DAAC=logs/hfplp_daac/<run>" --policy "DreamWaQ-FT=logs/dreamwaq_ft/<run>" \\
               --scenario all --out docs/results
Several checkpoints per variant (comma-separated, one per training seed, the same number for every
variant, or one for a variant trained once) run each scenario once per seed (``<out>/seed_<k>/``) and report mean ± std over the seeds,
with every seed's rows in ``<scenario>_seeds.csv``:
    hfplp-eval --policy "HFPLP-DAAC=runs/hfplp_daac/s1,runs/hfplp_daac/s2,runs/hfplp_daac/s3" ...
Scenarios: joint_tracking (Fig. 1), disturbance (Figs. 2-3), ablation (Fig. 6), kp (Fig. 7),
payload (Figs. 8-9), impact (Table I), tsne (Fig. 10), terrain (Fig. 11), return (the deterministic
episode return beside Fig. 4: every variant's policy mean on one seed and one set of commands),
random_forces (success rate and ATE walking under the training's random forces, at 0, 0.5, 1 and 1.5 times
their range: what stage 2 is trained for), or all.

Each finished scenario also leaves ``<scenario>.result.json`` in the output folder, so scenarios can run
in separate processes (side by side on one GPU) and ``--report-only`` joins them into one report.
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import os
import sys
import time

__all__ = ["SCENARIOS", "main"]


def _scenarios():
    from hfplp_newton.evaluation import analysis, experiments, impact, random_forces, returns

    return {
        "joint_tracking": experiments.joint_tracking,
        "disturbance": experiments.disturbance_adaptation,
        "ablation": experiments.ablation_ate,
        "kp": experiments.actuator_mismatch,
        "payload": experiments.payload,
        "impact": impact.impact,
        "tsne": analysis.tsne_actions,
        "terrain": analysis.terrain_traversal,
        "return": returns.evaluation_return,
        "random_forces": random_forces.random_forces,
    }


SCENARIOS = ("joint_tracking", "disturbance", "ablation", "kp", "payload", "impact", "tsne", "terrain", "return",
             "random_forces")


def _parse_policies(items: list[str]) -> dict[str, list[str]]:
    """``NAME=CKPT[,CKPT...]`` -> {variant: checkpoints}, one checkpoint per training seed."""
    from hfplp_newton.evaluation.common import VARIANTS
    from hfplp_newton.rl.runner import find_checkpoint
    from hfplp_newton.tools.cli import parse_named

    policies = {}
    for item in items:
        name, paths = parse_named(item, "--policy NAME=CHECKPOINT[,CHECKPOINT...]")
        if name not in VARIANTS:
            raise ValueError(f"--policy: unknown variant {name!r}; variants are {', '.join(VARIANTS)}")
        policies[name] = paths
        for path in paths:
            find_checkpoint(path)  # fail now, not after an hour of other scenarios
    if not policies:
        raise ValueError("give at least one --policy NAME=CHECKPOINT")
    return policies


def _run_scenario(fn, runs: list, out: str, name: str) -> dict:
    """``fn`` on one experiment, or on one per training seed joined as mean ± std (per-seed rows in a CSV)."""
    from hfplp_newton.evaluation.common import save_csv
    from hfplp_newton.evaluation.seeds import join_seed_tables, seed_rows

    if len(runs) == 1:
        return fn(runs[0])
    results = [fn(run) for run in runs]
    tables = [r["table"] for r in results]
    per_seed = save_csv(os.path.join(out, f"{name}_seeds.csv"), seed_rows(tables))
    return {"title": f"{results[0]['title']}: mean ± std over {len(runs)} training seeds (figures: seed 1)",
            "table": join_seed_tables(tables), "figures": results[0]["figures"],
            "csv": [per_seed, *(results[0].get("csv") or [])]}


def _jsonable(data):
    """``data`` with numpy scalars turned into Python numbers."""
    return json.loads(json.dumps(data, default=lambda o: o.item() if hasattr(o, "item") else str(o)))


def _relative_files(result: dict, out: str) -> dict:
    """``result`` with its figure and CSV paths relative to ``out``, so that the folder can move."""
    return {**result, **{k: [os.path.relpath(p, out) for p in result.get(k) or []] for k in ("figures", "csv")}}


def _report_only(args: argparse.Namespace) -> int:
    """Join the saved scenario results in ``args.out`` (in the paper's order) into report.md."""
    from hfplp_newton.evaluation.common import Experiment
    from hfplp_newton.evaluation.report import write_report

    results, described = [], None
    for name in SCENARIOS:
        path = os.path.join(args.out, f"{name}.result.json")
        if os.path.isfile(path):
            with open(path) as f:
                result = json.load(f)
            experiment = result.pop("experiment")
            described = described or experiment
            for key in ("figures", "csv"):
                result[key] = [os.path.join(args.out, p) for p in result.get(key) or []]
            results.append(result)
    if not results:
        raise FileNotFoundError(f"no <scenario>.result.json in {args.out!r}: run the scenarios first")
    exp = Experiment(**{**described, "out_dir": args.out})
    print(f"[hfplp-eval] report of {len(results)} scenarios: {write_report(exp, results)}")
    return 0


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(prog="hfplp-eval", description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--policy", action="append", default=[], metavar="NAME=CKPT[,CKPT...]",
                   help="a variant and its checkpoint (one per training seed, comma-separated)")
    p.add_argument("--scenario", nargs="+", default=["all"], choices=[*SCENARIOS, "all"])
    p.add_argument("--out", default="eval_results", help="folder for CSV, PNG and report.md")
    p.add_argument("--device", default="auto")
    p.add_argument("--trials", type=int, default=5, help="trials (parallel envs) per condition")
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--time-scale", type=float, default=1.0, help="shorten every trial (smoke runs), 0 < s <= 1")
    p.add_argument("--report-only", action="store_true",
                   help="write report.md from the <scenario>.result.json files already in --out")
    args = p.parse_args(argv)
    from hfplp_newton.config import ConfigError
    from hfplp_newton.device import resolve_device
    from hfplp_newton.evaluation.common import Experiment
    from hfplp_newton.evaluation.report import write_report
    from hfplp_newton.evaluation.seeds import per_seed_experiments
    from hfplp_newton.io import atomic_write_json

    try:
        if args.report_only:
            return _report_only(args)
        if args.trials < 1 or not 0.0 < args.time_scale <= 1.0:
            raise ValueError(f"--trials must be >= 1 and 0 < --time-scale <= 1, got {args.trials}, {args.time_scale}")
        seeds = _parse_policies(args.policy)
        exp = Experiment({n: ",".join(p) for n, p in seeds.items()}, args.out, resolve_device(args.device), args.trials,
                         args.seed, args.time_scale)
        runs = per_seed_experiments(exp, seeds) if any(len(p) > 1 for p in seeds.values()) else [
            dataclasses.replace(exp, policies={n: p[0] for n, p in seeds.items()})]
        names = SCENARIOS if "all" in args.scenario else tuple(args.scenario)
        table = _scenarios()
        results = []
        for name in names:
            t0 = time.monotonic()
            print(f"[hfplp-eval] {name} ...", flush=True)
            result = _run_scenario(table[name], runs, args.out, name)
            results.append(result)
            saved = {**_relative_files(result, args.out), "experiment": dataclasses.asdict(exp)}
            atomic_write_json(os.path.join(args.out, f"{name}.result.json"), _jsonable(saved))
            print(f"[hfplp-eval] {name}: {len(result['table'])} rows, {len(result['figures'])} figures "
                  f"({time.monotonic() - t0:.0f} s)", flush=True)
        report = write_report(exp, results)
    except (ConfigError, FileNotFoundError, ValueError) as err:
        print(f"hfplp-eval: error: {err}", file=sys.stderr)
        return 2
    print(f"[hfplp-eval] report: {report}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
