"""The estimator A/B plot (tools/experiments/plot_estimator_ab.py) reads the walk and estimator CSVs it is given."""

import os

import pytest

from .conftest import load_experiment

plot_estimator_ab = load_experiment("plot_estimator_ab")


def _walk(path):
    rows = ["policy,sim,damping,vel_tracking_error_mps,falls,speed_mps",
            "a_s1,own,0.0,0.2,0,1.2", "a_s2,own,0.0,0.2,0,1.4", "a_s1,own,2.0,0.1,0,0.9", "a_s2,own,2.0,0.1,0,0.9",
            "a_s1,sim2sim,0.0,0.5,0,0.5", "b_s1,own,0.0,0.1,0,1.0"]
    path.write_text("\n".join(rows) + "\n")
    return str(path)


def _check(path):
    path.write_text('condition,axis,true_mean_mps,estimate_mean_mps,rms_error_mps,r2\n'
                    'as trained,x,0.0,0.0,0.2,0.8\n"flat, v_x 1 m/s, damping 0",x,1.3,1.0,0.3,-1\n'
                    '"flat, v_x 1 m/s, damping 0",y,0.0,0.1,0.1,-1\n"flat, v_x 0.5 m/s, damping 2",x,0.4,0.5,0.1,-1\n'
                    '"flat, v_x 1 m/s, damping 2",x,0.9,0.85,0.1,-1\n')
    return str(path)


def test_speed_curves_average_an_arms_seeds_on_the_own_sim_only(tmp_path):
    curves = plot_estimator_ab.speed_curves(_walk(tmp_path / "w.csv"))
    dampings, mean, std = curves["a"]
    assert dampings == [0.0, 2.0] and mean.tolist() == pytest.approx([1.3, 0.9]) and std[0] == pytest.approx(0.1)
    assert curves["b"][0] == [0.0]


def test_estimate_points_take_the_1_mps_flat_walks_along_x(tmp_path):
    arm, points = plot_estimator_ab.estimate_points(_check(tmp_path / "estimator_check_detached_s2.csv"))
    assert arm == "detached" and points == [(0.0, 1.3, 1.0), (2.0, 0.9, 0.85)]
    with pytest.raises(ValueError, match="unnamed.csv"):
        plot_estimator_ab.estimate_points(_check(tmp_path / "unnamed.csv"))


def test_the_plot_is_written_and_a_missing_file_is_named(tmp_path, capsys):
    out = str(tmp_path / "ab.png")
    walk, check = _walk(tmp_path / "w.csv"), _check(tmp_path / "c_a_s1.csv")
    assert plot_estimator_ab.main([out, walk, check]) == 0 and os.path.getsize(out) > 0
    assert plot_estimator_ab.main([out, walk, str(tmp_path / "gone_a_s1.csv")]) == 2
    assert "gone_a_s1.csv" in capsys.readouterr().err
