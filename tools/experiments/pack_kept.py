"""Pack the kept checkpoints of the stage-1 runs of a device call, slim, so that the walk test of every
kept checkpoint (time to walk, issue "HFPLP as the paper defines it") can run here afterwards.

A device call brings back at most 8 files of 16 MiB each (the device README): a checkpoint with its
optimizer state is 7.8 MB, the actor alone 1.4 MB. For every run under RUNS_ROOT/<task>/<run>/ this
slims (actor only) each ``model_N.pt`` newer than NEWER_THAN that is not slimmed yet, into
CACHE/<task>/<run>/, and writes one tar per task, OUT_DIR/kept_<task>.tar, of as many as fit in --max-mib
(atomically), shared out between the runs and spread over each run's iterations, its first and newest included. ``tools/experiments/device_ingest.sh`` unpacks them into logs/kept/.

Usage: python tools/experiments/pack_kept.py RUNS_ROOT NEWER_THAN CACHE OUT_DIR [--max-mib 15]
"""

from __future__ import annotations

import argparse
import os
import tarfile
from pathlib import Path

from hfplp_newton.rl.runner import list_checkpoints, slim_checkpoint


def kept_checkpoints(run: Path, newer_than: float) -> list[Path]:
    """``model_N.pt`` of ``run`` modified after ``newer_than`` (a POSIX time), by iteration."""
    try:
        found = list_checkpoints(str(run))
    except FileNotFoundError:
        return []
    return [Path(p) for _, p in found if Path(p).stat().st_mtime > newer_than]


def spread(files: list[Path], count: int) -> list[Path]:
    """``count`` of ``files`` (one run's, oldest first) evenly spaced over them, the first and the newest included."""
    if count >= len(files):
        return list(files)
    if count <= 0:
        return []
    if count == 1:
        return [files[-1]]
    last = len(files) - 1
    return [files[round(i * last / (count - 1))] for i in range(count)]


def spread_that_fit(runs: list[list[Path]], max_bytes: int) -> list[Path]:
    """As many of each run's ``files`` (oldest first) as fit in ``max_bytes`` together, shared out one run at a time
    and spread over each run's iterations (:func:`spread`): every run keeps its newest and its first, so the time to
    walk of each run can be read off (2026-12-25: the newest alone that fit left seed 1 two of its nine)."""
    counts = [0] * len(runs)
    sizes = [max((f.stat().st_size for f in files), default=0) for files in runs]  # the slims of one task are one size
    total = 0
    grew = True
    while grew:
        grew = False
        for i, files in enumerate(runs):
            if counts[i] >= len(files) or total + sizes[i] > max_bytes:
                continue
            counts[i] += 1
            total += sizes[i]
            grew = True
    return [f for files, n in zip(runs, counts) for f in spread(files, n)]


def pack_task(task_dir: Path, newer_than: float, cache: Path, out_dir: Path, max_bytes: int) -> Path | None:
    """Slim the new checkpoints of every run of one task and write ``kept_<task>.tar``; None if none."""
    slims: list[list[Path]] = []
    for run in sorted(p for p in task_dir.iterdir() if p.is_dir()):
        dst_dir = cache / task_dir.name / run.name
        dst_dir.mkdir(parents=True, exist_ok=True)
        slims.append([])
        for ckpt in kept_checkpoints(run, newer_than):
            dst = dst_dir / ckpt.name
            if not dst.exists():
                slim_checkpoint(str(ckpt), str(dst), keep_critic=False)
            slims[-1].append(dst)
    if not any(slims):
        return None
    out = out_dir / f"kept_{task_dir.name}.tar"
    tmp = out.with_name(out.name + ".tmp")
    with tarfile.open(tmp, "w") as tar:
        for f in spread_that_fit(slims, max_bytes):
            tar.add(f, arcname=str(f.relative_to(cache)))
    os.replace(tmp, out)
    return out


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("runs_root", type=Path, help="folder of <task>/<run>/model_N.pt")
    p.add_argument("newer_than", type=Path, help="a file: only checkpoints written after it are packed")
    p.add_argument("cache", type=Path, help="where the slim copies are kept between packs")
    p.add_argument("out_dir", type=Path)
    p.add_argument("--max-mib", type=float, default=15.0, help="size limit of each tar [MiB]")
    args = p.parse_args()
    for path in (args.runs_root, args.newer_than, args.out_dir):
        if not path.exists():
            p.error(f"no such file or folder: {str(path)!r}")
    if args.max_mib <= 0:
        p.error(f"--max-mib must be positive, got {args.max_mib}")
    newer_than = args.newer_than.stat().st_mtime
    for task_dir in sorted(d for d in args.runs_root.iterdir() if d.is_dir()):
        out = pack_task(task_dir, newer_than, args.cache, args.out_dir, int(args.max_mib * 2**20))
        if out is not None:
            print(f"[pack_kept] {out} ({out.stat().st_size / 2**20:.1f} MiB)")


if __name__ == "__main__":
    main()
