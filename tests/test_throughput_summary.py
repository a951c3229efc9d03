"""The throughput summary (tools/experiments/throughput_summary.py) on hand-made progress.csv files."""

import json

import pytest

from hfplp_newton.evaluation.common import save_csv

from .conftest import load_experiment

summary = load_experiment("throughput_summary")


def _progress(path, steps, collection=0.5, learning=0.25, first=0):
    save_csv(path, [{"iteration": first + k, "steps_per_s": s, "collection_time_s": collection,
                     "learning_time_s": learning} for k, s in enumerate(steps)])
    return str(path)


def test_a_run_alone_leaves_out_its_warm_up_and_gives_what_collection_alone_would_make(tmp_path):
    csv = _progress(tmp_path / "alone.csv", [10.0, 20.0, 300.0, 300.0, 310.0, 290.0])
    a = summary.alone_summary(summary.read_part(csv), skip=2)
    assert a["iterations"] == [2, 5]
    assert a["steps_per_s"] == 300 and a["steps_per_s_std"] == round((200 / 3) ** 0.5)
    # 300 env-steps/s over 0.75 s an iteration: 225 steps an iteration, collected in 0.5 s
    assert a["collection_alone_steps_per_s"] == 450


def test_a_group_sums_its_runs_without_their_warm_up_and_last_iteration(tmp_path, capsys):
    alone = _progress(tmp_path / "alone.csv", [1.0, 100.0, 100.0, 100.0])
    # the last iteration of a run side by side is fast: the others have finished
    a = _progress(tmp_path / "a.csv", [1.0, 40.0, 40.0, 999.0])
    # a resumed run: its second call is iterations 10-13
    b = _progress(tmp_path / "b.csv", [7.0, 7.0, 7.0, 7.0, 1.0, 50.0, 50.0, 999.0], first=6)
    out = tmp_path / "tp.json"
    assert summary.main([str(out), "--card", "test card", "--alone", f"one={alone}", "--skip", "1",
                         "--group", f"two={a},{b}@10:13", "--group-skip", "1", "--baseline", "one"]) == 0
    data = json.loads(out.read_text())
    group = data["groups"]["two"]
    assert [r["steps_per_s"] for r in group["per_run"]] == [40, 50]
    assert group["per_run"][1]["iterations"] == [11, 12]
    assert group["total_steps_per_s"] == 90 and group["ratio_to_one"] == 0.9
    assert data["card"] == "test card" and "90 env-steps/s" in capsys.readouterr().out


@pytest.mark.parametrize("spec, message", [
    ("{csv}@5", "PATH@FIRST:LAST"),
    ("{csv}@9:3", "FIRST <= LAST"),
    ("{csv}@50:60", "no iteration"),
])
def test_a_bad_iteration_span_is_named(tmp_path, spec, message):
    csv = _progress(tmp_path / "p.csv", [1.0, 2.0, 3.0, 4.0, 5.0])
    with pytest.raises(ValueError, match=message):
        summary.read_part(spec.format(csv=csv))


def test_a_baseline_that_is_no_run_alone_is_named(tmp_path, capsys):
    csv = _progress(tmp_path / "p.csv", [1.0, 2.0, 3.0, 4.0, 5.0, 6.0, 7.0, 8.0])
    with pytest.raises(SystemExit):
        summary.main([str(tmp_path / "o.json"), "--card", "c", "--group", f"g={csv}", "--baseline", "nope"])
    assert "'nope'" in capsys.readouterr().err
    assert not (tmp_path / "o.json").exists()
