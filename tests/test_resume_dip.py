"""tools/experiments/resume_dip.py refuses what it cannot measure, naming the bad value."""

import os
import sys

import pytest
import torch

sys.path.insert(0, os.path.join(os.path.dirname(__file__), "..", "tools", "experiments"))
import resume_dip  # noqa: E402


def test_resume_dip_refuses_an_unknown_arm_and_a_checkpoint_without_terrain_levels(tmp_path):
    with pytest.raises(ValueError, match="unknown arm 'half'"):
        resume_dip.level_trace("unused.pt", "half", 4, 1.0, 1)
    plain = tmp_path / "model_1.pt"
    torch.save({"model_state_dict": {}, "infos": {"env_state": {"commands": {}}}}, plain)
    with pytest.raises(ValueError, match="no terrain levels"):
        resume_dip.level_trace(str(plain), "skip", 4, 1.0, 1)
    few = tmp_path / "model_2.pt"
    torch.save({"infos": {"env_state": {"terrain": {"levels": torch.zeros(2, dtype=torch.long)}}}}, few)
    with pytest.raises(ValueError, match="the levels of 2 envs"):
        resume_dip.level_trace(str(few), "skip", 4, 1.0, 1)
    assert resume_dip.main([str(plain), str(tmp_path / "out.csv")]) == 2
