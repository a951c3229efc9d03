"""The per-joint-type table of joint reports (tools/experiments/joint_report_table.py) on hand-made reports."""

import os

import pytest

from hfplp_newton.evaluation.common import save_csv

from .conftest import load_experiment

jrt = load_experiment("joint_report_table")


def _report(path, thigh_rms, share):
    fields = {f: 0.5 for f, _, _ in jrt.FIELDS}
    save_csv(path, [
        {"leg": "FL", "joint": "all", "phase": "stance", **fields | {"rms_q_err_rad": 9.0}},  # a leg row: not in the table
        {"leg": "all", "joint": "all", "phase": "stance", **fields | {"tau_ff_share": share}},
        {"leg": "all", "joint": "thigh", "phase": "stance", **fields | {"rms_q_err_rad": thigh_rms}},
        {"leg": "all", "joint": "thigh", "phase": "swing", **fields | {"rms_q_err_rad": 7.0}},
    ])
    return str(path)


def test_table_gives_mean_and_std_over_seeds_per_joint_type(tmp_path, capsys):
    a, b = _report(tmp_path / "a.csv", 0.2, 0.4), _report(tmp_path / "b.csv", 0.4, 0.6)
    rows = {(r["policy"], r["joint"]): r for r in jrt.table({"sampled": [a, b], "one": [a]})}
    assert rows[("sampled", "thigh")]["rms_q_err_rad_mean"] == pytest.approx(0.3)
    assert rows[("sampled", "thigh")]["rms_q_err_rad_std"] == pytest.approx(0.1)
    assert rows[("sampled", "all")]["tau_ff_share_mean"] == pytest.approx(0.5)
    assert set(rows) == {("sampled", "all"), ("sampled", "thigh"), ("one", "all"), ("one", "thigh")}
    assert jrt.main([f"sampled={a},{b}", "--csv", str(tmp_path / "t.csv")]) == 0
    out = capsys.readouterr().out
    assert "| sampled (2) | thigh | 0.300 ± 0.100 |" in out and os.path.isfile(tmp_path / "t.csv")


def test_bad_groups_and_old_reports_get_one_error_naming_them(tmp_path, capsys):
    assert jrt.main(["nogroup.csv"]) == 2
    assert "expected NAME=CSV[,CSV...], got 'nogroup.csv'" in capsys.readouterr().err
    old = tmp_path / "old.csv"
    save_csv(str(old), [{"leg": "all", "phase": "stance", "rms_q_err_rad": 0.2}])
    assert jrt.main([f"x={old}"]) == 2
    err = capsys.readouterr().err
    assert "lacks the columns" in err and "joint" in err and str(old) in err
    assert jrt.main([f"x={tmp_path / 'none.csv'}"]) == 2
    assert "none.csv" in capsys.readouterr().err
