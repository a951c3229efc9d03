"""The deterministic learning curve (tools/experiments/eval_return_curve.py) on hand-made evaluation_return CSVs."""

import os

import pytest

from hfplp_newton.evaluation.common import save_csv

from .conftest import load_experiment

curve = load_experiment("eval_return_curve")


def _returns(path, variant, returns, fell):
    save_csv(path, [{"variant": variant, "episode": i, "return": r, "fell": str(f)} for i, (r, f) in
                    enumerate(zip(returns, fell))])
    return path


def test_each_checkpoint_gives_its_variants_mean_return_spread_and_falls_in_iteration_order(tmp_path):
    late = _returns(tmp_path / "a.csv", "HFPLP-DAAC", [4.0, 8.0], [False, True])
    early = _returns(tmp_path / "b.csv", "HFPLP-DAAC", [1.0, 1.0, 4.0], [True, True, False])
    other = _returns(tmp_path / "c.csv", "DreamWaQ-FT", [10.0], [False])
    out = str(tmp_path / "curve")
    assert curve.main([out, f"838={late}", f"169={early}", f"848={other}"]) == 0
    rows = curve.curve_rows([(838, str(late)), (169, str(early)), (848, str(other))])
    assert [(r["variant"], r["iteration"]) for r in rows] == [("DreamWaQ-FT", 848), ("HFPLP-DAAC", 169),
                                                               ("HFPLP-DAAC", 838)]
    assert rows[1]["return"] == 2.0 and rows[1]["falls"] == 2 and rows[1]["episodes"] == 3
    assert rows[2]["return"] == 6.0 and rows[2]["return_episode_std"] == 2.0 and rows[2]["falls"] == 1
    assert all(os.path.isfile(out + ext) for ext in (".csv", ".png", ".md"))
    assert "| HFPLP-DAAC | 838 | 6.00 ± 2.00 | 1 of 2 |" in open(out + ".md").read()


def test_a_point_without_its_iteration_is_named(tmp_path, capsys):
    with pytest.raises(SystemExit):
        curve.main([str(tmp_path / "curve"), "evaluation_return.csv"])
    assert "'evaluation_return.csv' is not ITERATION=CSV" in capsys.readouterr().err
