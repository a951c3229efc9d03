"""tools/experiments/unfinished_runs.py: the resumable state of unfinished runs survives a new checkout."""

from __future__ import annotations

import json

import pytest

from tests.conftest import load_experiment

ur = load_experiment("unfinished_runs")


def write_checkpoint(path, it, slim=False):
    """A checkpoint of iteration ``it``: full (with an optimizer state, so it can resume) unless ``slim``."""
    import torch

    data = {"actor_state_dict": {}, "iter": it}
    torch.save(data if slim else {**data, "optimizer_state_dict": {}}, path)


def iteration_of(path):
    import torch

    return torch.load(path, weights_only=False)["iter"]


def make_run(path, max_iterations, iterations, base=False, slim=False):
    path.mkdir(parents=True)
    (path / "config.json").write_text(json.dumps({"train": {"max_iterations": max_iterations}}))
    (path / "progress.csv").write_text("iteration\n" + "".join(f"{i}\n" for i in range(iterations[-1] + 1)))
    for it in iterations:
        write_checkpoint(path / f"model_{it}.pt", it, slim)
    if base:
        (path / "base").mkdir()
        (path / "base" / "config.json").write_text("{}")
        (path / "base" / "model_900.pt").write_bytes(b"frozen base")
    return path


def test_save_keeps_the_newest_checkpoint_of_unfinished_runs_only(tmp_path):
    repo, store = tmp_path / "repo", tmp_path / "repo" / "store"
    daac = make_run(repo / "logs/s2/hfplp_daac/2026-12-23_seed2", 1000, [400, 450], base=True)
    make_run(repo / "logs/s2/hfplp_ft/2026-12-21_seed1", 1000, [950, 999])
    lines = ur.save([repo / "logs/s2"], store, repo)
    kept = store / "logs/s2/hfplp_daac/2026-12-23_seed2"
    assert sorted(p.name for p in kept.iterdir()) == ["base", "config.json", "model_450.pt", "progress.csv"]
    assert (kept / "base" / "model_900.pt").read_bytes() == b"frozen base"
    assert not (store / "logs/s2/hfplp_ft").exists()  # finished at model_999 of 1000
    assert len(lines) == 1 and "iteration 450 of 999" in lines[0]
    # the run goes on and then finishes: the store follows, and drops it at the end
    write_checkpoint(daac / "model_500.pt", 500)
    ur.save([repo / "logs/s2"], store, repo)
    assert sorted(p.name for p in kept.glob("model_*.pt")) == ["model_500.pt"]
    write_checkpoint(daac / "model_999.pt", 999)
    assert "dropped" in ur.save([repo / "logs/s2"], store, repo)[0]
    assert not kept.exists()


def test_save_leaves_out_a_run_whose_newest_checkpoint_cannot_resume(tmp_path):
    """A slim checkpoint (no optimizer state) serves evaluation and fine-tuning only: storing it would promise a run
    that --resume refuses (the stage-1 seed 2 of 2026-12-20, kept slim only, could not go on)."""
    repo, store = tmp_path / "repo", tmp_path / "repo" / "store"
    make_run(repo / ".device/s1/logs/hfplp/2026-12-20_paper_s2", 3000, [1300], slim=True)
    make_run(repo / ".device/ab/tf32/logs/hfplp/2026-12-25_paper_s2", 3000, [1200])
    lines = ur.save([repo / ".device/s1/logs", repo / ".device/ab"], store, repo)
    assert not (store / ".device/s1").exists()
    assert iteration_of(store / ".device/ab/tf32/logs/hfplp/2026-12-25_paper_s2/model_1200.pt") == 1200
    assert any("slim" in line and "paper_s2" in line and "cannot resume" in line for line in lines)


def test_restore_brings_runs_back_to_a_new_checkout_without_overwriting_newer_ones(tmp_path):
    old, new = tmp_path / "old", tmp_path / "new"
    make_run(old / "logs/s2/hfplp_daac/r_seed2", 1000, [450], base=True)
    make_run(old / "logs/s2/dreamwaq_ft/r_seed2", 1000, [300])
    store = tmp_path / "store"
    ur.save([old / "logs"], store, old)
    make_run(new / "logs/s2/dreamwaq_ft/r_seed2", 1000, [350])  # this checkout trained it further
    lines = ur.restore(store, new)
    back = new / "logs/s2/hfplp_daac/r_seed2"
    assert iteration_of(back / "model_450.pt") == 450
    assert (back / "base" / "model_900.pt").exists() and (back / "progress.csv").exists()
    assert sorted(p.name for p in (new / "logs/s2/dreamwaq_ft/r_seed2").glob("model_*.pt")) == ["model_350.pt"]
    assert any("kept" in line and "350" in line for line in lines)


def test_bad_inputs_name_the_bad_value(tmp_path):
    with pytest.raises(SystemExit, match="no folder"):
        ur.save([tmp_path / "absent"], tmp_path / "store", tmp_path)
    run = tmp_path / "logs" / "r"
    run.mkdir(parents=True)
    (run / "config.json").write_text("{}")
    (run / "model_3.pt").write_bytes(b"x")
    with pytest.raises(SystemExit, match="max_iterations"):
        ur.save([tmp_path / "logs"], tmp_path / "store", tmp_path)
    with pytest.raises(SystemExit, match="outside the repository"):
        ur.save([tmp_path / "logs"], tmp_path / "store", tmp_path / "elsewhere")


def test_keep_writes_a_finished_run_slim_with_its_files_and_refuses_an_unfinished_one(tmp_path):
    import torch

    run = make_run(tmp_path / "logs" / "s2" / "hfplp_daac" / "r", 10, [5], base=True)
    full = {"actor_state_dict": {"w": torch.ones(2)}, "critic_state_dict": {"v": torch.zeros(1)},
            "optimizer_state_dict": {"state": {}}, "iter": 9, "infos": None}
    torch.save(full, run / "model_9.pt")
    dest = tmp_path / "checkpoints" / "hfplp_daac_rough_s2"
    assert "kept iteration 9" in ur.keep(run, dest)
    kept = torch.load(dest / "model_9.pt", weights_only=False)
    assert set(kept) == {"actor_state_dict", "critic_state_dict", "iter", "infos"}  # no optimizer state
    assert torch.equal(kept["actor_state_dict"]["w"], torch.ones(2))
    assert (dest / "config.json").read_text() == (run / "config.json").read_text()
    assert (dest / "progress.csv").exists() and (dest / "base" / "model_900.pt").read_bytes() == b"frozen base"
    assert not (dest / "model_5.pt").exists()
    with pytest.raises(SystemExit, match="exists"):
        ur.keep(run, dest)
    short = make_run(tmp_path / "logs" / "s2" / "hfplp_ft" / "r", 10, [4])
    with pytest.raises(SystemExit, match="unfinished \\(iteration 4 of 9\\)"):
        ur.keep(short, tmp_path / "checkpoints" / "x")
    with pytest.raises(SystemExit, match="no run folder"):
        ur.keep(tmp_path / "absent", tmp_path / "checkpoints" / "y")


def test_extend_lengthens_finished_runs_so_that_save_keeps_them_and_refuses_a_shortening(tmp_path):
    repo, store = tmp_path / "repo", tmp_path / "repo" / "store"
    ft = make_run(repo / "logs/s2/hfplp_ft/2026-12-25_seed1", 1000, [999])
    daac = make_run(repo / "logs/s2/hfplp_daac/2026-12-25_seed1", 1000, [999], base=True)
    assert ur.save([repo / "logs/s2"], store, repo) == []  # finished: nothing to keep
    # every run is checked before any is changed: a run at 1500 of 2000 is not lengthened by --to 1500
    longer = make_run(repo / "logs/s2/dreamwaq_ft/2026-12-25_seed1", 2000, [1500])
    with pytest.raises(SystemExit, match="does not lengthen .*iteration 1500"):
        ur.extend([ft, longer], 1500)
    assert json.loads((ft / "config.json").read_text())["train"]["max_iterations"] == 1000
    with pytest.raises(SystemExit, match="no run folder"):
        ur.extend([tmp_path / "absent"], 2000)
    lines = ur.extend([ft, daac], 2000)
    assert len(lines) == 2 and "1000 -> 2000" in lines[0]
    assert json.loads((ft / "config.json").read_text())["train"]["max_iterations"] == 2000
    saved = ur.save([repo / "logs/s2"], store, repo)
    assert sum("iteration 999 of 1999" in line for line in saved) == 2
    assert (store / "logs/s2/hfplp_daac/2026-12-25_seed1/base/model_900.pt").exists()
    assert iteration_of(store / "logs/s2/hfplp_ft/2026-12-25_seed1/model_999.pt") == 999
