"""The Kp-sweep plot of the deploy loop's pd_fraction (tools/experiments/plot_pd_fraction.py), on hand-made tables."""

import os

import pytest

from hfplp_newton.evaluation.common import save_csv

from .conftest import load_experiment

plot = load_experiment("plot_pd_fraction")


def _sweep(path, errors, fell=()):
    save_csv(str(path), [{"sweep": "kp", "value": kp, "vel_tracking_error_mps": e, "fell": int(kp in fell)}
                         for kp, e in zip((10.0, 20.0, 40.0), errors)])


def test_the_plot_reads_every_policy_and_fraction_and_counts_the_falls(tmp_path):
    _sweep(tmp_path / "a_pd1.csv", [0.5, 0.2, 0.3], fell=(40.0,))
    _sweep(tmp_path / "a_pd0.25.csv", [0.25, 0.2, 0.22])
    assert plot.read_sweep(str(tmp_path / "a_pd1.csv")) == ([10.0, 20.0, 40.0], [0.5, 0.2, 0.3], 1)
    out = tmp_path / "p.png"
    assert plot.main([str(out), str(tmp_path), "a", "--fractions", "1,0.25"]) == 0
    assert os.path.getsize(out) > 0 and not os.path.exists(str(out) + ".tmp.png")


def test_a_missing_table_is_named(tmp_path, capsys):
    _sweep(tmp_path / "a_pd1.csv", [0.5, 0.2, 0.3])
    with pytest.raises(SystemExit):
        plot.main([str(tmp_path / "p.png"), str(tmp_path), "a", "--fractions", "1,0.5"])
    assert "a_pd0.5.csv" in capsys.readouterr().err


def test_a_table_of_another_kind_is_refused(tmp_path):
    save_csv(str(tmp_path / "x.csv"), [{"scenario": "walk", "vel_tracking_error_mps": 0.1}])
    with pytest.raises(ValueError, match="not a hfplp-sim2sim --sweep kp table"):
        plot.read_sweep(str(tmp_path / "x.csv"))
