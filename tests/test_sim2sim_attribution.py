"""The transfer attribution tool (tools/experiments/sim2sim_attribution.py): its arguments and its table."""

import os

import pytest

from .conftest import load_experiment

attribution = load_experiment("sim2sim_attribution")


def _row(policy, mjcf, error, speed, falls=0):
    return {"policy": policy, "mjcf": mjcf, "vel_tracking_error_mps": str(error), "falls": str(falls), "speed_mps": str(speed)}


def test_the_table_gives_each_arm_per_mjcf_its_seeds_mean_std_and_orders_the_labels():
    rows = [_row("h_s1", "scene cone", 0.3, 0.7), _row("h_s2", "scene cone", 0.1, 0.9, falls=1),
            _row("h_s1", "shipped", 0.2, 0.8), _row("h_s2", "shipped", 0.2, 0.8), _row("h_s1", "damping 4", 0.5, 0.5),
            _row("d", "shipped", 0.25, 0.75)]
    text = attribution.tables(rows)
    lines = text.splitlines()
    assert lines[0] == "| MJCF | h (2): error [m/s] | speed [m/s] | d (1): error [m/s] | speed [m/s] |"
    assert [line.split(" | ")[0] for line in lines[2:]] == ["| shipped", "| scene cone", "| damping 4"]
    assert "| scene cone | 0.200 ± 0.100 (1 fell) | 0.80 ± 0.10 | - | - |" in text
    assert "| damping 4 | - | - | - | - |" in text  # seed 2 did not walk it
    assert "| shipped | 0.200 ± 0.000 | 0.80 ± 0.00 | 0.250 ± 0.000 | 0.75 ± 0.00 |" in text


def test_bad_arguments_are_refused_by_name_before_any_rollout(tmp_path, capsys):
    out = str(tmp_path / "a.csv")
    for argv, needle in ((["--mjcfs", "shipped,soft"], "got 'soft' in --mjcfs 'shipped,soft'"),
                         (["--seconds", "1"], "--seconds must be above 1 s, got 1.0")):
        with pytest.raises(SystemExit):
            attribution.main([*argv, out, f"a={tmp_path}"])
        assert needle in capsys.readouterr().err
    assert attribution.main([out, f"a={tmp_path / 'missing'}"]) == 2
    assert "expected NAME=RUN with an existing run folder or checkpoint" in capsys.readouterr().err
    assert not os.path.exists(out)
