"""The CENet check (tools/experiments/estimator_check.py): bad arguments are refused by name before any rollout,
and a policy without CENet is named."""

import os

import pytest

from .conftest import load_experiment

estimator_check = load_experiment("estimator_check")


def test_bad_arguments_are_refused_by_name(tmp_path, capsys):
    out = str(tmp_path / "e.csv")
    for argv, needle in ((["--damping", "1,-2"], "got '-2'"), (["--commands", "1,x"], "got '1,x'"),
                         (["--commands", "nan"], "got 'nan'"), (["--seconds", "1"], "--seconds must be above 2 s, got 1.0"),
                         (["--envs", "0"], "--envs must be at least 1, got 0")):
        with pytest.raises(SystemExit):
            estimator_check.main([*argv, out, str(tmp_path)])
        assert needle in capsys.readouterr().err
    assert estimator_check.main([out, str(tmp_path / "missing")]) == 2
    assert "no run folder or checkpoint" in capsys.readouterr().err
    assert not os.path.exists(out)


def test_a_policy_without_cenet_is_named(tiny_hfplp_run, tmp_path, capsys):
    out = str(tmp_path / "e.csv")
    assert estimator_check.main(["--envs", "2", "--seconds", "2.2", out, tiny_hfplp_run]) == 2
    assert "has no CENet velocity estimator" in capsys.readouterr().err
    assert not os.path.exists(out)


def test_the_rows_compare_the_estimate_with_the_true_velocity(tiny_variants, tmp_path):
    from hfplp_newton.io import read_csv_rows

    out = str(tmp_path / "e.csv")
    argv = ["--envs", "2", "--seconds", "2.3", "--damping", "0,3", "--commands", "1", out, tiny_variants["DreamWaQ-FT"]]
    assert estimator_check.main(argv) == 0
    rows = read_csv_rows(out)
    assert [(r["condition"], r["axis"]) for r in rows] == [("as trained", "x"), ("as trained", "y"), ("as trained", "z"),
                                                            ("flat, v_x 1 m/s, damping 0", "x"), ("flat, v_x 1 m/s, damping 3", "x")]
    for r in rows:
        bias = abs(float(r["estimate_mean_mps"]) - float(r["true_mean_mps"]))
        assert float(r["rms_error_mps"]) >= bias - 1e-6  # the rms error holds the bias
        assert float(r["r2"]) <= 1.0
