"""The walk-against-damping tool (tools/experiments/walk_vs_damping.py): its arguments and its tables."""

import os

import pytest

from .conftest import load_experiment

walk_vs_damping = load_experiment("walk_vs_damping")


def test_dampings_parse_in_order_without_repeats_and_a_bad_one_is_named():
    assert walk_vs_damping.parse_dampings("0, 2,4,2", "--damping") == [0.0, 2.0, 4.0]
    for bad in ("-1", "x", "nan", "inf", "1,,2"):
        with pytest.raises(ValueError, match=r"--own .*got '(-1|x|nan|inf|)'"):
            walk_vs_damping.parse_dampings(bad, "--own")


def _row(policy, sim, damping, error, falls=0, speed=""):
    return {"policy": policy, "sim": sim, "damping": str(damping), "vel_tracking_error_mps": str(error),
            "falls": str(falls), "speed_mps": str(speed)}


def test_tables_give_each_arm_its_seeds_mean_std_falls_and_speed_and_mark_what_is_missing():
    rows = [_row("a_s1", "sim2sim", 2.0, 0.1, speed=0.8), _row("a_s2", "sim2sim", 2.0, 0.3, falls=1, speed=0.6),
            _row("a_s1", "sim2sim", 0.0, 0.2, speed=1.1),  # seed 2 did not run damping 0
            _row("a_s1", "own", 4.0, 0.5), _row("a_s2", "own", 4.0, 0.5), _row("b", "own", 4.0, 0.25)]
    text = walk_vs_damping.tables(rows)
    own, sim2sim = text.split("sim2sim: walk")
    assert "| a (2) | 0.500 ± 0.000 |" in own and "| b (1) | 0.250 ± 0.000 |" in own
    assert "speed" not in own  # rows of a table written before the own sim's walk test gave a speed
    assert "error, damping 0 [m/s] | error, damping 2 [m/s] | speed, damping 0 [m/s] | speed, damping 2 [m/s]" in sim2sim
    assert "| a (2) | - | 0.200 ± 0.100 (1 fell) | - | 0.70 ± 0.10 |" in sim2sim
    assert "| b (1) |" not in sim2sim  # b ran in the own sim only
    rows += [_row("c_s1", "own", 0.0, 0.3, speed=1.3), _row("c_s2", "own", 0.0, 0.1, speed=1.1), _row("a_s1", "own", 0.0, 0.2)]
    own = walk_vs_damping.tables(rows).split("sim2sim: walk")[0]
    assert "| error, damping 0 [m/s] | error, damping 4 [m/s] | speed, damping 0 [m/s] | speed, damping 4 [m/s] |" in own
    assert "| c (2) | 0.200 ± 0.100 | - | 1.20 ± 0.10 | - |" in own
    assert "| a (2) | - | 0.500 ± 0.000 | - | - |" in own


def test_a_bad_run_or_damping_is_refused_by_name_before_any_rollout(tmp_path, capsys):
    out = str(tmp_path / "w.csv")
    assert walk_vs_damping.main([out, f"p={tmp_path / 'missing'}"]) == 2
    assert "missing" in capsys.readouterr().err
    with pytest.raises(SystemExit):
        walk_vs_damping.main(["--damping", "2,-3", out, f"p={tmp_path}"])
    assert "'-3'" in capsys.readouterr().err
    assert not os.path.exists(out)


@pytest.mark.parametrize("variant", ["DreamWaQ-FT", "HFPLP-DAAC"])  # a DAAC run finds its base beside it
def test_an_own_sim_only_walk_exports_nothing(tiny_variants, tmp_path, monkeypatch, variant):
    def no_export(*args):
        raise AssertionError("exported a policy with no sim2sim damping to walk")

    monkeypatch.setattr(walk_vs_damping, "export_policy", no_export)
    out = tmp_path / "w.csv"
    assert walk_vs_damping.main(["--damping", "", "--own", "0", "--seconds", "1.5", str(out),
                                 f"d_s1={tiny_variants[variant]}"]) == 0
    rows = out.read_text().splitlines()
    assert len(rows) == 2 and rows[1].startswith("d_s1,own,0")
