"""tools/experiments/device_ingest.sh unpacks a device call's files so that the next call resumes from them: the
stage-2 runs keep their newest checkpoint alone in logs/s2 (small enough to carry), the older ones kept aside, and
the unfinished ones are kept in checkpoints/unfinished, where a new checkout finds them."""

import os
import shutil
import subprocess
import tarfile

import torch

_INGEST = os.path.join(os.path.dirname(__file__), "..", "tools", "experiments", "device_ingest.sh")


def _tar(path, root, members):
    with tarfile.open(path, "w") as t:
        for m in members:
            t.add(os.path.join(root, m), arcname=m)


def test_a_stage2_call_leaves_each_run_its_newest_checkpoint_and_keeps_the_older(tmp_path):
    repo = tmp_path / "repo"
    (repo / "tools" / "experiments").mkdir(parents=True)
    shutil.copy(_INGEST, repo / "tools" / "experiments" / "device_ingest.sh")
    shutil.copy(os.path.join(os.path.dirname(_INGEST), "unfinished_runs.py"), repo / "tools" / "experiments")
    run = "s2/hfplp_ft/2026-12-21_18-41-38_seed1"
    (repo / "logs" / run).mkdir(parents=True)
    (repo / "logs" / run / "model_236.pt").write_bytes(b"older")  # from the call before
    # what a resuming call brings back
    call = tmp_path / "call"
    (call / "call_logs").mkdir(parents=True)
    (call / "call_logs" / "gpu.txt").write_text("NVIDIA H100\n")
    (call / "call_logs" / "s2_hfplp_ft_seed1_latest.txt").write_text(f"/tmp/{run}/model_480.pt\n")
    (call / run).mkdir(parents=True)
    (call / run / "progress.csv").write_text("iteration\n480\n")
    (call / run / "config.json").write_text('{"train": {"max_iterations": 1000}}')
    files = tmp_path / "files"
    files.mkdir()
    _tar(files / "call_logs.tar", call, ["call_logs"])
    _tar(files / "s2_logs.tar", call, ["s2"])
    torch.save({"actor_state_dict": {}, "iter": 480, "optimizer_state_dict": {}}, files / "s2_hfplp_ft_seed1_latest.pt")
    r = subprocess.run(["bash", str(repo / "tools" / "experiments" / "device_ingest.sh"), str(files), "logs/device/c1"],
                       capture_output=True, text=True, cwd=repo)
    assert r.returncode == 0, r.stderr
    kept = sorted(p.name for p in (repo / "logs" / run).glob("model_*.pt"))
    assert kept == ["model_480.pt"] and torch.load(repo / "logs" / run / "model_480.pt")["iter"] == 480
    assert (repo / "logs" / run / "progress.csv").read_text() == "iteration\n480\n"
    aside = repo / "logs" / "device" / "c1" / "s2.replaced" / "hfplp_ft" / "2026-12-21_18-41-38_seed1" / "model_236.pt"
    assert aside.read_bytes() == b"older"  # nothing is lost
    stored = repo / "checkpoints" / "unfinished" / "logs" / run
    assert sorted(p.name for p in stored.iterdir()) == ["config.json", "model_480.pt", "progress.csv"]
    assert torch.load(stored / "model_480.pt")["iter"] == 480


def test_a_tf32ab_call_leaves_each_run_a_run_folder_to_close(tmp_path):
    """The plateau runs of the tf32ab stage are stage 1 from scratch: their newest checkpoint comes back as a run
    folder (checkpoint, config, progress) in .device/ab/, which stage1_closing.sh can take as a base."""
    repo = tmp_path / "repo"
    (repo / "tools" / "experiments").mkdir(parents=True)
    shutil.copy(_INGEST, repo / "tools" / "experiments" / "device_ingest.sh")
    shutil.copy(os.path.join(os.path.dirname(_INGEST), "unfinished_runs.py"), repo / "tools" / "experiments")
    call = tmp_path / "call"
    (call / "call_logs").mkdir(parents=True)
    (call / "call_logs" / "gpu.txt").write_text("NVIDIA H100\n")
    run = "ab/tf32/logs/hfplp/2026-12-25_06-47-12_paper_s2"
    (call / "call_logs" / "ab_tf32_s2_latest.txt").write_text(f"/tmp/{run}/model_1200.pt\n")
    (call / "call_logs" / "ab_tf32_s2_config.json").write_text('{"seed": 2, "train": {"max_iterations": 3000}}')
    (call / "call_logs" / "ab_tf32_s2_progress.csv").write_text("iteration\n1200\n")
    files = tmp_path / "files"
    files.mkdir()
    _tar(files / "call_logs.tar", call, ["call_logs"])
    torch.save({"actor_state_dict": {}, "iter": 1200, "optimizer_state_dict": {}}, files / "ab_tf32_s2_latest.pt")  # cut by the call's time
    r = subprocess.run(["bash", str(repo / "tools" / "experiments" / "device_ingest.sh"), str(files), "logs/device/c1"],
                       capture_output=True, text=True, cwd=repo)
    assert r.returncode == 0, r.stderr
    folder = repo / ".device" / run
    assert sorted(p.name for p in folder.iterdir()) == ["config.json", "model_1200.pt", "progress.csv"]
    assert torch.load(folder / "model_1200.pt")["iter"] == 1200 and '"seed": 2' in (folder / "config.json").read_text()
    assert not (repo / ".device" / "s1").exists()  # a call without stage-1 logs leaves .device/s1 as it was
    # short of its 3000 iterations, its resumable state is kept where a new checkout finds it
    stored = repo / "checkpoints" / "unfinished" / ".device" / run
    assert sorted(p.name for p in stored.iterdir()) == ["config.json", "model_1200.pt", "progress.csv"]
