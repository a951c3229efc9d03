"""Multi-process training through rsl-rl's torch.distributed path, on CPU with gloo (2 processes)."""

import os
import re
import subprocess
import sys

from .conftest import TINY_TRAIN


def test_two_processes_stay_in_sync(tmp_path):
    cmd = [sys.executable, "-m", "torch.distributed.run", "--standalone", "--nproc-per-node", "2",
           "-m", "hfplp_newton.tools.train", "--task", "dreamwaq", "--logdir", str(tmp_path), *TINY_TRAIN]
    out = subprocess.run(cmd, capture_output=True, text=True, timeout=600, env={**os.environ, "OMP_NUM_THREADS": "1"})
    assert out.returncode == 0, out.stderr[-3000:]
    # the two processes share stdout, so another line may follow a checksum before its newline does
    sums = dict(re.findall(r"rank (\d): policy checksum ([-+]?\d\.\d+e[-+]\d+)", out.stdout))
    assert set(sums) == {"0", "1"}
    # gradients (PPO's and the CENet's) were averaged and parameters broadcast: identical policies
    assert sums["0"] == sums["1"]
    assert "(rank 1 of 2)" in out.stdout and "(rank 0 of 2)" in out.stdout
    runs = os.listdir(tmp_path / "dreamwaq")
    assert len(runs) == 1  # only rank 0 writes
    files = os.listdir(tmp_path / "dreamwaq" / runs[0])
    assert "model_1.pt" in files and "config.json" in files
