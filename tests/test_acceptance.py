"""The stage-1 acceptance verdict on hand-made check CSVs (no physics)."""

import os

import pytest

from hfplp_newton.evaluation.acceptance import judge_stage1
from hfplp_newton.evaluation.common import save_csv as _write


def _checks(tmp_path, *, walk_err=0.1, tau_ff=6.0, tau_pd=2.0, rms=0.05, s2s_err=0.1, push_falls=(0,) * 8, stance_columns=True):
    share = tau_ff / (tau_ff + tau_pd)
    walk = [
        {"iteration": 100, "wall_time_s": 50.0, "vel_tracking_error_mps": 0.9, "falls": 3, "walks": 0,
         "stance_rms_q_err_rad": 0.3, "stance_tau_ff_share": 0.2},
        {"iteration": 300, "wall_time_s": 150.0, "vel_tracking_error_mps": walk_err, "falls": 0, "walks": int(walk_err < 0.2),
         "stance_rms_q_err_rad": rms, "stance_tau_ff_share": share},
        {"iteration": 200, "wall_time_s": 100.0, "vel_tracking_error_mps": 0.12, "falls": 0, "walks": 1,
         "stance_rms_q_err_rad": 0.07, "stance_tau_ff_share": 0.55},
    ]
    if not stance_columns:  # a walk test written before 2026-12-18
        walk = [{k: v for k, v in r.items() if not k.startswith("stance_")} for r in walk]
    _write(tmp_path / "walk_test.csv", walk)
    _write(tmp_path / "joint_report.csv", [
        {"leg": "FL", "phase": "stance", "samples": 10, "rms_q_err_rad": 0.5, "mean_abs_tau_ff_Nm": 0.0,
         "mean_abs_tau_pd_Nm": 9.0, "tau_ff_share": 0.0},
        {"leg": "all", "phase": "swing", "samples": 10, "rms_q_err_rad": 0.5, "mean_abs_tau_ff_Nm": 0.0,
         "mean_abs_tau_pd_Nm": 9.0, "tau_ff_share": 0.0},
        {"leg": "all", "phase": "stance", "samples": 40, "rms_q_err_rad": rms, "mean_abs_tau_ff_Nm": tau_ff,
         "mean_abs_tau_pd_Nm": tau_pd, "tau_ff_share": share},
    ])
    pushes = [("push", 0.3, f) for f in push_falls]  # one row per push trial (hfplp-sim2sim --push-trials)
    _write(tmp_path / "sim2sim.csv", [
        {"scenario": s, "vel_tracking_error_mps": e, "fell": f}
        for s, e, f in (("stand", 0.01, 0), ("walk", s2s_err, 0), *pushes, ("payload", 0.2, 0))
    ])
    return str(tmp_path)


def _criterion(verdict, name):
    return next(c for c in verdict["criteria"] if c["name"] == name)


def test_hybrid_policy_meeting_every_target_is_accepted(tmp_path):
    v = judge_stage1(_checks(tmp_path))
    assert v["hybrid"] and v["accepted"]
    assert v["iteration"] == 300  # the newest checkpoint, whatever the CSV's row order
    assert (v["first_walking_iteration"], v["first_walking_wall_time_s"]) == (200, 100.0)
    assert _criterion(v, "stance_tau_ff_share")["value"] == pytest.approx(0.75)


@pytest.mark.parametrize("bad, name", [
    ({"walk_err": 0.15}, "walk_error_mps"),            # the target is strict: < 0.15
    ({"tau_ff": 1.0, "tau_pd": 5.0}, "stance_tau_ff_share"),
    ({"rms": 0.081}, "stance_rms_q_err_rad"),
    ({"s2s_err": 0.2}, "sim2sim_walk_error_mps"),
    ({"push_falls": (0, 0, 0, 0, 0, 1, 0, 0)}, "sim2sim_push_falls"),  # one trial of eight is a miss
    ({"push_falls": (1,)}, "sim2sim_push_falls"),                      # a check with the single push
])
def test_one_missed_target_fails_the_run_and_names_it(tmp_path, bad, name):
    v = judge_stage1(_checks(tmp_path, **bad))
    assert not v["accepted"]
    assert [c["name"] for c in v["criteria"] if c["judged"] and not c["met"]] == [name]


def test_position_policy_reports_but_is_not_judged_on_stance_terms(tmp_path):
    v = judge_stage1(_checks(tmp_path, tau_ff=0.0, rms=0.4))
    assert not v["hybrid"] and v["accepted"]
    assert not _criterion(v, "stance_rms_q_err_rad")["judged"]
    assert _criterion(v, "stance_rms_q_err_rad")["value"] == pytest.approx(0.4)


def test_every_kept_checkpoint_is_judged_on_the_walk_and_stance_targets(tmp_path):
    v = judge_stage1(_checks(tmp_path, rms=0.09))
    assert [(c["iteration"], c["met"]) for c in v["checkpoints"]] == [(100, False), (200, True), (300, False)]
    assert (v["first_accepted_iteration"], v["first_accepted_wall_time_s"]) == (200, 100.0)
    assert v["checkpoints"][1]["stance_tau_ff_share"] == pytest.approx(0.55)
    # a position policy is judged on the walk alone there too; an old walk table leaves the stance unjudged
    position = judge_stage1(_checks(tmp_path, tau_ff=0.0))
    assert [c["met"] for c in position["checkpoints"]] == [False, True, True]
    old = judge_stage1(_checks(tmp_path, stance_columns=False))
    assert [c["met"] for c in old["checkpoints"]] == [None, None, None] and old["first_accepted_iteration"] is None


def test_missing_csv_is_one_error_naming_it(tmp_path):
    _checks(tmp_path)
    os.remove(tmp_path / "joint_report.csv")
    with pytest.raises(FileNotFoundError, match="joint_report.csv"):
        judge_stage1(str(tmp_path))


def test_a_sim2sim_check_without_a_push_is_refused_by_name(tmp_path):
    _checks(tmp_path, push_falls=())
    with pytest.raises(ValueError, match="sim2sim.csv needs at least one row with {'scenario': 'push'}"):
        judge_stage1(str(tmp_path))


def test_from_the_plateau_on_sums_up_the_kept_checkpoints_there():
    from hfplp_newton.evaluation.acceptance import from_plateau

    checkpoints = [{"iteration": 100, "walk_error_mps": 0.9, "met": False},
                   {"iteration": 200, "walk_error_mps": 0.12, "met": True},
                   {"iteration": 300, "walk_error_mps": 0.30, "met": False}]
    late = from_plateau(checkpoints, 200)
    assert (late["kept"], late["meeting"]) == (2, 1)
    assert late["walk_error_mean_mps"] == pytest.approx(0.21) and late["walk_error_std_mps"] == pytest.approx(0.09)
    assert from_plateau(checkpoints, None, "still rising") == {"plateau_iteration": None, "reason": "still rising"}


def test_the_acceptance_tool_judges_from_the_runs_plateau_or_says_it_has_none(tmp_path):
    import json

    from .conftest import load_experiment

    tool = load_experiment("acceptance")
    checks = _checks(tmp_path / "checks")
    level = [min(i, 150) / 150 * 10.0 for i in range(400)]  # rises to iteration 150, then holds
    _write(tmp_path / "flat.csv", [{"iteration": i, "mean_reward": r} for i, r in enumerate(level)])
    assert tool.main([checks, str(tmp_path / "flat.csv")]) == 0
    late = json.load(open(os.path.join(checks, "acceptance.json")))["from_plateau"]
    assert 140 <= late["plateau_iteration"] <= 160 and (late["kept"], late["meeting"]) == (2, 2)
    _write(tmp_path / "rising.csv", [{"iteration": i, "mean_reward": i / 40} for i in range(400)])
    assert tool.main([checks, str(tmp_path / "rising.csv")]) == 0
    late = json.load(open(os.path.join(checks, "acceptance.json")))["from_plateau"]
    assert late["plateau_iteration"] is None and "still rising" in late["reason"]
