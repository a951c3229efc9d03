"""tools/experiments/device_carry.sh, in a throwaway git repository: what goes aside comes back, and the size it
reports is what a call would carry."""

import os
import shutil
import subprocess

_SCRIPT = os.path.join(os.path.dirname(__file__), "..", "tools", "experiments", "device_carry.sh")


def _repo(tmp_path):
    repo = tmp_path / "repo"
    (repo / "tools" / "experiments").mkdir(parents=True)
    shutil.copy(_SCRIPT, repo / "tools" / "experiments" / "device_carry.sh")
    (repo / "checkpoints").mkdir()
    (repo / "checkpoints" / "model.pt").write_bytes(b"x" * 3000)
    (repo / "docs" / "training").mkdir(parents=True)
    (repo / "docs" / "training" / "progress.csv").write_bytes(b"y" * 2000)
    (repo / "code.py").write_bytes(b"z" * 100)
    (repo / ".device").mkdir()
    (repo / ".device" / "site.tar").write_bytes(b"w" * 500)
    (repo / ".gitignore").write_text("/.device/\n")
    subprocess.run(["git", "init", "-q"], cwd=repo, check=True)
    subprocess.run(["git", "add", "."], cwd=repo, check=True)
    return repo


def _run(repo, tmp_path, *args):
    env = {**os.environ, "ASIDE": str(tmp_path / "aside")}
    return subprocess.run(["bash", "tools/experiments/device_carry.sh", *args], cwd=repo, env=env,
                          capture_output=True, text=True)


def test_device_carry_moves_checkpoints_and_docs_aside_and_back(tmp_path):
    repo = _repo(tmp_path)
    script_bytes = os.path.getsize(repo / "tools" / "experiments" / "device_carry.sh")
    gitignore = os.path.getsize(repo / ".gitignore")
    r = _run(repo, tmp_path, "size", ".device")
    assert r.returncode == 0, r.stderr
    assert f"tree {3000 + 2000 + 100 + script_bytes + gitignore} B + carried " in r.stdout
    r = _run(repo, tmp_path, "aside", ".device")
    assert r.returncode == 0, r.stderr
    assert not (repo / "checkpoints").exists() and not (repo / "docs").exists()
    assert f"tree {100 + script_bytes + gitignore} B + carried " in r.stdout  # the tracked files aside do not count
    r = _run(repo, tmp_path, "aside")
    assert r.returncode == 2 and "run 'back' first" in r.stderr  # a second aside would mix two calls' folders
    r = _run(repo, tmp_path, "back")
    assert r.returncode == 0, r.stderr
    assert (repo / "checkpoints" / "model.pt").read_bytes() == b"x" * 3000
    assert (repo / "docs" / "training" / "progress.csv").read_bytes() == b"y" * 2000


def test_device_carry_refuses_to_overwrite_and_names_a_missing_carry(tmp_path):
    repo = _repo(tmp_path)
    assert _run(repo, tmp_path, "aside").returncode == 0
    (repo / "docs").mkdir()  # something new in the tree where docs/ comes back
    r = _run(repo, tmp_path, "back")
    assert r.returncode == 2 and "docs is in the tree and in" in r.stderr
    assert (tmp_path / "aside" / "docs" / "training" / "progress.csv").is_file()  # nothing lost
    r = _run(repo, tmp_path, "size", "logs/s2")
    assert r.returncode == 2 and "no path logs/s2" in r.stderr
    assert _run(repo, tmp_path, "launch").returncode == 2
