"""The push-margin tool (tools/experiments/push_margin.py): its arguments, the margin it reads and its tables."""

import os

import pytest

from .conftest import load_experiment

push_margin = load_experiment("push_margin")


def test_an_unknown_mjcf_label_is_refused_by_name(tmp_path, capsys):
    with pytest.raises(SystemExit):
        push_margin.main(["--mjcfs", "shipped,soft", str(tmp_path / "m.csv"), f"a={tmp_path}"])
    err = capsys.readouterr().err
    assert "--mjcfs takes labels of shipped, ideal joints, no damping, no friction loss, scene feet" in err
    assert "got 'soft' in --mjcfs 'shipped,soft'" in err
    assert not os.path.exists(tmp_path / "m.csv")


def test_tables_order_damping_labels_by_value_and_mark_what_a_policy_did_not_run(tmp_path):
    rows = [{"policy": p, "mjcf": m, "value": 0.0, "fell": 0}
            for p, m in (("a_s1", "damping 4"), ("a_s1", "shipped"), ("a_s1", "damping 0.5"), ("b_s1", "shipped"))]
    text = push_margin.tables(rows)
    assert text.index("margin, shipped") < text.index("margin, damping 0.5") < text.index("margin, damping 4")
    assert "| b_s1 | 0 (none) | 0/1 | - | - | - | - |" in text
    assert "| b (1) | 0.0 ± 0.0 of 1 (0) | 0 | - | - | - | - |" in text


def test_the_margin_is_the_largest_push_below_the_first_fall():
    rows = [{"value": v, "fell": f} for v, f in ((40.0, "1"), (0.0, "0"), (20.0, "0"), (60.0, "0"), (80.0, "1"))]
    assert push_margin.margin(rows) == 20.0  # 60 N held, but 40 N did not: the margin stops at the first fall
    assert push_margin.margin([{"value": 0.0, "fell": "1"}]) == 0.0
    assert push_margin.margin([{"value": v, "fell": "0"} for v in (0.0, 50.0, 100.0)]) == 100.0


def test_with_several_trials_per_push_one_fall_ends_the_margin_whatever_the_row_order():
    """Trials at one push come from different starts and sides: one fall among them is a fall at that push."""
    rows = [{"value": v, "fell": f} for v, f in ((20.0, "0"), (40.0, "0"), (40.0, "1"), (40.0, "0"), (20.0, "0"), (60.0, "0"))]
    assert push_margin.falls_per_push(rows) == {20.0: (0, 2), 40.0: (1, 3), 60.0: (0, 1)}
    assert push_margin.margin(rows) == 20.0
    assert push_margin.margin(rows[::-1]) == 20.0


def test_a_bad_policy_argument_is_refused_by_name_before_any_rollout(tmp_path, capsys):
    out = str(tmp_path / "margin.csv")
    for spec in ("nosign", f"two={tmp_path},{tmp_path}", f"gone={tmp_path / 'missing_run'}"):
        assert push_margin.main([out, spec]) == 2
        assert f"expected NAME=RUN with an existing run folder or checkpoint, got {spec!r}" in capsys.readouterr().err
    assert not os.path.exists(out)
    with pytest.raises(SystemExit):
        push_margin.main(["--trials", "5", out, f"a={tmp_path}"])
    assert "--trials must be 1..4, got 5" in capsys.readouterr().err
    assert not os.path.exists(out)


def test_tables_give_each_arm_the_mean_and_std_of_its_seeds_falls(tmp_path, capsys):
    def trials(policy, falls_shipped, falls_ideal):
        rows = []
        for mjcf, falls in (("shipped", falls_shipped), ("ideal joints", falls_ideal)):
            for k, value in enumerate((0.0, 20.0, 40.0, 60.0)):
                rows += [{"policy": policy, "mjcf": mjcf, "value": value, "fell": int(k >= 4 - falls)}]
        return rows

    rows = trials("jt_s1", 1, 0) + trials("jt_s2", 3, 1) + trials("base", 0, 0)
    text = push_margin.tables(rows)
    assert "| jt_s2 | 0 (20, 40, 60) | 3/4 | 40 (60) | 1/4 |" in text  # one trial per push: no counts
    assert "| jt (2) | 2.0 ± 1.0 of 4 (1, 3) | 40, 0 | 0.5 ± 0.5 of 4 (0, 1) | 60, 40 |" in text
    assert "| base (" not in text  # no seed in its name: not an arm
    from hfplp_newton.evaluation.common import save_csv

    path = save_csv(str(tmp_path / "trials.csv"), rows)
    assert push_margin.main(["--from-csv", path]) == 0 and text in capsys.readouterr().out
    assert push_margin.main(["--from-csv", str(tmp_path / "none.csv")]) == 2
