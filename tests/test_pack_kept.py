"""A device call's kept checkpoints, packed slim (tools/experiments/pack_kept.py), on hand-made files."""

import os
import subprocess
import sys
import tarfile
import time

import torch

from .conftest import EXPERIMENTS, load_experiment

_PATH = os.path.join(EXPERIMENTS, "pack_kept.py")
pack_kept = load_experiment("pack_kept")


def _ckpt(path, it, mtime, pad=0):
    torch.save({"actor_state_dict": {"w": torch.full((4,), float(it))}, "critic_state_dict": {"v": torch.zeros(2)},
                "optimizer_state_dict": {"pad": torch.zeros(pad)}, "iter": it, "infos": None}, path)
    os.utime(path, (mtime, mtime))


def _tree(tmp_path):
    run = tmp_path / "logs" / "hfplp" / "2026-12-20_paper_s1"
    run.mkdir(parents=True)
    now = time.time()
    stamp = tmp_path / "call_t0"
    stamp.touch()
    os.utime(stamp, (now - 100, now - 100))
    _ckpt(run / "model_100.pt", 100, now - 200)   # an earlier call's: not packed
    for it in (200, 300, 1000):                     # this call's, model_1000 after model_300 by iteration
        _ckpt(run / f"model_{it}.pt", it, now - 50 + it / 100)
    (run / "progress.csv").write_text("iteration\n0\n")
    return run, stamp


def test_packs_this_calls_checkpoints_slim_and_by_iteration(tmp_path):
    run, stamp = _tree(tmp_path)
    assert [p.name for p in pack_kept.kept_checkpoints(run, stamp.stat().st_mtime)] == \
        ["model_200.pt", "model_300.pt", "model_1000.pt"]
    out = tmp_path / "out"
    out.mkdir()
    tar_path = pack_kept.pack_task(run.parent, stamp.stat().st_mtime, tmp_path / "cache", out, 2**30)
    assert tar_path == out / "kept_hfplp.tar"
    with tarfile.open(tar_path) as tar:
        names = sorted(tar.getnames())
        tar.extractall(tmp_path / "unpacked", filter="data")
    assert names == [f"hfplp/2026-12-20_paper_s1/model_{it}.pt" for it in (1000, 200, 300)]
    data = torch.load(tmp_path / "unpacked" / names[0], weights_only=False)
    assert set(data) == {"actor_state_dict", "iter", "infos"}   # the actor alone: no optimizer, no critic
    assert data["iter"] == 1000 and float(data["actor_state_dict"]["w"][0]) == 1000.0


def _files(tmp_path, name, count, size=100):
    files = []
    for i in range(count):
        f = tmp_path / f"{name}_{i}"
        f.write_bytes(b"x" * size)
        files.append(f)
    return files


def test_spread_keeps_the_first_and_the_newest_evenly_between(tmp_path):
    files = _files(tmp_path, "a", 9)
    assert pack_kept.spread(files, 5) == [files[i] for i in (0, 2, 4, 6, 8)]
    assert pack_kept.spread(files, 2) == [files[0], files[8]]
    assert pack_kept.spread(files, 1) == [files[8]]   # the newest alone
    assert pack_kept.spread(files, 0) == []
    assert pack_kept.spread(files, 12) == files


def test_what_fits_is_shared_between_the_runs(tmp_path):
    """Two runs of nine checkpoints and room for ten: five each, spread over each run (until 2026-12-25 the newest
    ten of the two were kept: the second run's nine and the first run's newest)."""
    a, b = _files(tmp_path, "a", 9), _files(tmp_path, "b", 9)
    kept = pack_kept.spread_that_fit([a, b], 1000)
    assert kept == [a[i] for i in (0, 2, 4, 6, 8)] + [b[i] for i in (0, 2, 4, 6, 8)]
    # an odd room goes to the first run; a short run leaves its share to the other
    assert pack_kept.spread_that_fit([a, b], 300) == [a[0], a[8], b[8]]
    short = _files(tmp_path, "c", 2)
    assert pack_kept.spread_that_fit([short, b], 1000) == short + [b[round(i * 8 / 7)] for i in range(8)]
    assert pack_kept.spread_that_fit([a, b], 99) == []
    assert pack_kept.spread_that_fit([a, b], 10**6) == a + b


def test_no_new_checkpoint_writes_no_tar(tmp_path):
    run, stamp = _tree(tmp_path)
    os.utime(stamp, None)  # after every checkpoint
    out = tmp_path / "out"
    out.mkdir()
    assert pack_kept.pack_task(run.parent, stamp.stat().st_mtime, tmp_path / "cache", out, 2**30) is None
    assert not list(out.iterdir())


def test_cli_names_a_missing_folder(tmp_path):
    r = subprocess.run([sys.executable, _PATH, str(tmp_path / "nope"), str(tmp_path), str(tmp_path / "c"), str(tmp_path)],
                       capture_output=True, text=True)
    assert r.returncode == 2 and "nope" in r.stderr
