"""The fine-tune comparison table (tools/experiments/finetune_summary.py) on hand-made check CSVs."""

import os

from hfplp_newton.evaluation.common import save_csv

from .conftest import load_experiment

summary = load_experiment("finetune_summary")


def _run(folder, walk_err, falls, rms, push_fell=(0,), std=0.8, share=0.3):
    os.makedirs(folder)
    save_csv(os.path.join(folder, "walk_test.csv"), [
        {"iteration": 0, "wall_time_s": 0.0, "vel_tracking_error_mps": 0.05, "falls": 0, "walks": 1,
         "stance_rms_q_err_rad": 0.4, "stance_tau_ff_share": 0.2},
        {"iteration": 600, "wall_time_s": 9.0, "vel_tracking_error_mps": walk_err, "falls": falls, "walks": 0,
         "stance_rms_q_err_rad": rms, "stance_tau_ff_share": share},
    ])
    save_csv(os.path.join(folder, "joint_report.csv"), [
        {"leg": "all", "phase": "swing", "rms_q_err_rad": 9.0, "tau_ff_share": 0.9},
        {"leg": "all", "phase": "stance", "rms_q_err_rad": rms, "tau_ff_share": 0.3},
    ])
    save_csv(os.path.join(folder, "sim2sim.csv"), [
        {"scenario": "walk", "vel_tracking_error_mps": 0.2, "fell": 0},
        *({"scenario": "push", "vel_tracking_error_mps": 0.3 + 0.1 * k, "fell": f} for k, f in enumerate(push_fell)),
    ])  # one push row per trial (hfplp-sim2sim --push-trials)
    # iterations 591-600 are averaged (window 10); 590 is not
    save_csv(os.path.join(folder, "progress.csv"), [
        {"iteration": it, "mean_reward": 100.0 if it == 590 else 2.0, "action_std": std, "terrain_level": ""}
        for it in range(588, 601)
    ])


def test_candidates_get_mean_and_std_over_seeds_and_falls_are_counted(tmp_path, capsys):
    _run(str(tmp_path / "paper_s1"), 0.2, 0, 0.3, std=0.7)
    _run(str(tmp_path / "paper_s2"), 0.4, 0, 0.5, std=0.9)
    _run(str(tmp_path / "ctl_s1"), 0.1, 1, 0.4, push_fell=(0, 1, 0, 0))
    values = summary.run_values(str(tmp_path / "paper_s1"), 600, 10)
    assert values["reward"] == 2.0 and values["stance_rms"] == 0.3  # the 'all' stance row, the window's mean
    _run(str(tmp_path / "trials" / "x_s1"), 0.1, 0, 0.4, push_fell=(0, 0))
    assert abs(summary.run_values(str(tmp_path / "trials" / "x_s1"), 600, 10)["sim2sim_push"] - 0.35) < 1e-12  # the trials' mean
    os.makedirs(tmp_path / "paper_resumed_s1")  # a run record without checks: skipped, not an error
    save_csv(str(tmp_path / "paper_resumed_s1" / "progress.csv"), [{"iteration": 600, "mean_reward": 1.0}])
    assert summary.main([str(tmp_path)]) == 0
    assert "skipped" in capsys.readouterr().err
    assert summary.main([str(tmp_path)]) == 0
    lines = {line.split(" |")[0]: line for line in capsys.readouterr().out.splitlines() if line.startswith("| ")}
    paper, ctl = lines["| paper (2)"], lines["| ctl (1)"]
    assert "0.300 ± 0.100" in paper and "0.400 ± 0.100" in paper and "0.800 ± 0.100" in paper  # walk, rms, std
    assert paper.rstrip(" |").endswith("-")  # no reward report, no terrain level: shown as '-'
    assert ctl.count("fell in 1 of 1") == 2  # the walk test and the push (one trial of four fell)
    assert summary.main([str(tmp_path), "--iteration", "700"]) == 2
    assert "no row for iteration 700" in capsys.readouterr().err


def test_trend_gives_mean_and_std_over_seeds_at_every_shared_checkpoint(tmp_path, capsys):
    import csv

    _run(str(tmp_path / "paper_s1"), 0.2, 0, 0.3, share=0.4)
    _run(str(tmp_path / "paper_s2"), 0.4, 0, 0.5, share=0.6)
    out = str(tmp_path / "trend")
    assert summary.main([str(tmp_path), "--trend", out]) == 0
    rows = list(csv.DictReader(open(out + ".csv")))
    assert [int(r["iteration"]) for r in rows] == [0, 600] and os.path.getsize(out + ".png") > 0
    assert float(rows[1]["stance_tau_ff_share_mean"]) == 0.5 and abs(float(rows[1]["stance_tau_ff_share_std"]) - 0.1) < 1e-12
    assert float(rows[0]["stance_rms_q_err_rad_std"]) == 0.0
    # a walk table without the stance columns (written before 2026-12-18) is named
    path = tmp_path / "paper_s2" / "walk_test.csv"
    path.write_text("iteration,wall_time_s,vel_tracking_error_mps,falls,walks\n0,0,0.05,0,1\n600,9,0.4,0,0\n")
    assert summary.main([str(tmp_path), "--trend", out]) == 2
    assert "paper_s2: walk_test.csv has no stance columns" in capsys.readouterr().err


def test_a_second_phase_counts_its_iterations_from_its_start(tmp_path, capsys):
    import csv

    _run(str(tmp_path / "phase2_s1"), 0.25, 0, 0.3)
    out = str(tmp_path / "trend")
    assert summary.main([str(tmp_path), "--start", "phase2=600", "--iteration", "1200", "--trend", out]) == 0
    assert "0.250 ± 0.000" in next(line for line in capsys.readouterr().out.splitlines() if line.startswith("| phase2"))
    assert [int(r["iteration"]) for r in csv.DictReader(open(out + ".csv"))] == [600, 1200]
    # pooled with a first phase kept in another folder, both on one axis of total iterations
    _run(str(tmp_path / "first" / "paper_s1"), 0.4, 0, 0.3)
    assert summary.main([str(tmp_path / "first"), str(tmp_path), "--start", "phase2=600", "--trend", out]) == 0
    assert "| phase2 (1) | 0.050 ± 0.000" in capsys.readouterr().out  # its own iteration 0 is the total 600
    assert [(r["candidate"], int(r["iteration"])) for r in csv.DictReader(open(out + ".csv"))] == [
        ("paper", 0), ("paper", 600), ("phase2", 600), ("phase2", 1200)]
    assert summary.main([str(tmp_path), "--start", "phase2"]) == 2
    assert "expected --start CANDIDATE=ITERATION (an iteration count), got 'phase2'" in capsys.readouterr().err
    assert summary.main([str(tmp_path), "--start", "nope=5", "--iteration", "605"]) == 2
    assert "no row for iteration 605" in capsys.readouterr().err
    assert summary.main([str(tmp_path), "--start", "nope=5"]) == 2
    err = capsys.readouterr().err
    assert "--start names no candidate" in err and "['nope']" in err
