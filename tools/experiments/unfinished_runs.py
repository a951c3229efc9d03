"""Keep the training runs that have not reached their last iteration across checkouts.

``logs/`` and ``.device/`` are git-ignored, and a new checkout holds only what landed: a multi-session run (stage 2's
seeds need about four device calls each, a session lends three) is lost with its checkout unless its resumable
state is committed. ``save`` copies, for every unfinished run under each ROOT, what ``hfplp-train --resume`` needs
(the newest full checkpoint with its optimizer state, ``config.json``, ``progress.csv``, and a DAAC run's frozen
``base/``) into STORE under the run's path relative to the repository (``logs/s2/hfplp_daac/<run>/`` is kept as
``STORE/logs/s2/hfplp_daac/<run>/``), and drops from STORE the runs that have finished since. A run whose newest
checkpoint is slim (no optimizer state: it cannot resume) is left out, and said so. ``restore`` copies
every stored run back to its path, never over a newer checkpoint there.

A run is unfinished while its newest ``model_N.pt`` is below ``train.max_iterations - 1`` of its ``config.json``
(rsl-rl saves ``model_{max_iterations - 1}.pt`` at the end of a run). Finished runs are committed slim, in their own
folder of ``checkpoints/`` (``hfplp_newton.rl.runner.slim_checkpoint``).

``keep`` writes such a folder from a finished run: its last checkpoint slim (with the critic), ``config.json``,
``progress.csv`` and a DAAC run's ``base/``.

``extend`` gives finished runs a new length (``train.max_iterations`` of their ``config.json``, as the resume that
trains them on would write it), so that ``save`` keeps them until they reach it: the stage-2 runs that ended at 1000
iterations and go on to 2000 (``docs/gpu_runbook.md``) survive a new checkout before their resume comes.

Usage: python tools/experiments/unfinished_runs.py save ROOT... [--store checkpoints/unfinished]
       python tools/experiments/unfinished_runs.py restore [--store checkpoints/unfinished]
       python tools/experiments/unfinished_runs.py keep RUN DEST   (e.g. logs/s2/hfplp_daac/<run> checkpoints/hfplp_daac_rough_s2)
       python tools/experiments/unfinished_runs.py extend RUN... --to 2000   (then save)
"""

from __future__ import annotations

import argparse
import json
import shutil
import sys
from pathlib import Path

from hfplp_newton.rl.runner import list_checkpoints, resumable, slim_checkpoint

REPO = Path(__file__).resolve().parents[2]
STORE = Path("checkpoints/unfinished")
RUN_FILES = ("config.json", "progress.csv")


def newest_checkpoint(run: Path) -> tuple[int, Path] | None:
    """(iteration, path) of the run's newest ``model_N.pt``; None if it has none."""
    try:
        it, path = list_checkpoints(str(run))[-1]
    except FileNotFoundError:
        return None
    return it, Path(path)


def last_iteration(run: Path) -> int:
    """The iteration of the checkpoint that ends the run: ``train.max_iterations - 1`` of its ``config.json``."""
    cfg = run / "config.json"
    try:
        return int(json.loads(cfg.read_text())["train"]["max_iterations"]) - 1
    except (OSError, ValueError, KeyError, TypeError) as err:
        raise SystemExit(f"unfinished_runs: {cfg} names no train.max_iterations ({err})") from err


def runs_under(root: Path) -> list[Path]:
    """Every run folder under ``root`` (a folder with a ``config.json`` and a ``model_N.pt``), not a DAAC ``base/``."""
    return sorted(
        c.parent for c in root.rglob("config.json") if c.parent.name != "base" and newest_checkpoint(c.parent)
    )


def copy_run_files(src: Path, dst: Path, checkpoint: Path, write_checkpoint=shutil.copy2) -> None:
    """``checkpoint`` (written by ``write_checkpoint(src, dst)``) and the run files of ``src`` into the folder ``dst``,
    over what is there; ``src``'s ``base/`` where ``dst`` has none."""
    write_checkpoint(checkpoint, dst / checkpoint.name)
    for name in RUN_FILES:
        if (src / name).exists():
            shutil.copy2(src / name, dst / name)
    if (src / "base").is_dir() and not (dst / "base").exists():
        shutil.copytree(src / "base", dst / "base")


def copy_run(src: Path, dst: Path, checkpoint: Path, write_checkpoint=shutil.copy2) -> None:
    """``checkpoint``, the run files and ``base/`` of ``src`` into ``dst``, replacing what was there (via a sibling)."""
    tmp = dst.with_name(dst.name + ".tmp")
    shutil.rmtree(tmp, ignore_errors=True)
    tmp.mkdir(parents=True)
    copy_run_files(src, tmp, checkpoint, write_checkpoint)
    shutil.rmtree(dst, ignore_errors=True)
    tmp.rename(dst)


def relative_to_repo(run: Path, repo: Path) -> Path:
    try:
        return run.resolve().relative_to(repo)
    except ValueError as err:
        raise SystemExit(f"unfinished_runs: run {run} is outside the repository {repo}") from err


def save(roots: list[Path], store: Path, repo: Path = REPO) -> list[str]:
    """Keep every unfinished run under ``roots`` in ``store``; drop the stored ones that finished. Returns a line
    per run saying what was done."""
    lines = []
    for root in roots:
        if not root.is_dir():
            raise SystemExit(f"unfinished_runs: no folder {root}")
        for run in runs_under(root):
            it, ckpt = newest_checkpoint(run)
            dst = store / relative_to_repo(run, repo)
            last = last_iteration(run)
            if it >= last:
                if dst.exists():
                    shutil.rmtree(dst)
                    lines.append(f"finished at iteration {it}, dropped from the store: {run}")
                continue
            if newest_checkpoint(dst) == (it, dst / ckpt.name):
                lines.append(f"already stored at iteration {it}: {run}")
                continue
            if not resumable(str(ckpt)):
                lines.append(f"not stored: {ckpt.name} of {run} is slim (no optimizer state), so it cannot resume")
                continue
            copy_run(run, dst, ckpt)
            lines.append(f"stored at iteration {it} of {last}: {run} -> {dst}")
    return lines


def restore(store: Path, repo: Path = REPO) -> list[str]:
    """Copy every stored run back to its path under ``repo``, unless that path holds a checkpoint as new or newer."""
    lines = []
    if not store.is_dir():
        return [f"nothing stored in {store}"]
    for kept in runs_under(store):
        it, ckpt = newest_checkpoint(kept)
        dst = repo / kept.relative_to(store)
        there = newest_checkpoint(dst) if dst.is_dir() else None
        if there and there[0] >= it:
            lines.append(f"kept {dst}: it has iteration {there[0]}, the store {it}")
            continue
        if dst.is_dir():  # an older state of the run: its files stay, the stored ones go beside and over them
            copy_run_files(kept, dst, ckpt)
        else:
            copy_run(kept, dst, ckpt)
        lines.append(f"restored iteration {it}: {dst}")
    return lines


def keep(run: Path, dest: Path) -> str:
    """The finished ``run`` as the checkpoint folder ``dest`` (which must not exist): its last checkpoint slim, with
    the critic, beside its run files and ``base/``. Returns a line saying what was written."""
    found = newest_checkpoint(run) if run.is_dir() else None
    if found is None:
        raise SystemExit(f"unfinished_runs: {run} is no run folder (no model_N.pt)")
    it, ckpt = found
    last = last_iteration(run)
    if it < last:
        raise SystemExit(f"unfinished_runs: {run} is unfinished (iteration {it} of {last}); keep takes finished runs")
    if dest.exists():
        raise SystemExit(f"unfinished_runs: {dest} exists; keep writes a new folder")
    copy_run(run, dest, ckpt, lambda src, dst: slim_checkpoint(str(src), str(dst), keep_critic=True))
    return f"kept iteration {it} (slim): {run} -> {dest}"


def extend(runs: list[Path], iterations: int) -> list[str]:
    """Set ``train.max_iterations`` of each run's ``config.json`` to ``iterations`` (atomically), which must be
    beyond its newest checkpoint and not below its length now. Every run is checked before any is changed.
    Returns a line per run."""
    from hfplp_newton.io import atomic_write_json

    checked = []
    for run in runs:
        found = newest_checkpoint(run) if run.is_dir() else None
        if found is None:
            raise SystemExit(f"unfinished_runs: {run} is no run folder (no model_N.pt)")
        last = last_iteration(run)
        if iterations - 1 <= found[0] or iterations - 1 < last:
            raise SystemExit(f"unfinished_runs: --to {iterations} does not lengthen {run} (its newest checkpoint is "
                             f"iteration {found[0]}, its length {last + 1})")
        checked.append((run, found[0], last))
    lines = []
    for run, it, last in checked:
        cfg = json.loads((run / "config.json").read_text())
        cfg["train"]["max_iterations"] = iterations
        atomic_write_json(str(run / "config.json"), cfg)
        lines.append(f"extended {run}: {last + 1} -> {iterations} iterations (newest checkpoint {it})")
    return lines


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    sub = parser.add_subparsers(dest="verb", required=True)
    p_save = sub.add_parser("save", help="keep the unfinished runs under each ROOT in the store")
    p_save.add_argument("roots", nargs="+", type=Path, help="folders of runs, e.g. logs/s2 .device/s1/logs")
    p_restore = sub.add_parser("restore", help="copy the stored runs back to their paths")
    for p in (p_save, p_restore):
        p.add_argument("--store", type=Path, default=REPO / STORE, help="default: %(default)s")
    p_keep = sub.add_parser("keep", help="a finished run as a slim checkpoint folder")
    p_keep.add_argument("run", type=Path)
    p_keep.add_argument("dest", type=Path)
    p_extend = sub.add_parser("extend", help="give finished runs a new length, so that save keeps them")
    p_extend.add_argument("runs", nargs="+", type=Path)
    p_extend.add_argument("--to", type=int, required=True, metavar="ITERATIONS",
                          help="the runs' new train.max_iterations")
    args = parser.parse_args(argv)
    if args.verb == "extend":
        lines = extend(args.runs, args.to)
    elif args.verb == "save":
        lines = save(args.roots, args.store)
    elif args.verb == "restore":
        lines = restore(args.store)
    else:
        lines = [keep(args.run, args.dest)]
    print("\n".join(lines) if lines else "unfinished_runs: no runs", file=sys.stdout)


if __name__ == "__main__":
    main()
