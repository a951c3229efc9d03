"""The joint report on hand-made trajectories: rms(q_ref - q) and the feed-forward share per leg and phase."""

from __future__ import annotations

import numpy as np
import pytest

from hfplp_newton.evaluation.joint_report import joint_report, leg_of_joints

LEGS = ["FL", "FR"]
JOINTS = ["FL_hip", "FL_knee", "FR_hip", "FR_knee"]


def test_legs_are_matched_by_name_prefix():
    assert leg_of_joints(JOINTS, LEGS).tolist() == [0, 0, 1, 1]
    with pytest.raises(ValueError, match="RL_hip"):
        leg_of_joints(["RL_hip"], LEGS)


def test_report_splits_stance_and_swing_and_weighs_ff_against_pd():
    steps = 4
    # FL in stance on the first two steps, FR on the last two
    stance = np.array([[1, 0], [1, 0], [0, 1], [0, 1]], dtype=bool)
    q = np.zeros((steps, 4))
    q_ref = np.where(np.repeat(stance, 2, axis=1), 0.1, 0.3)  # 0.1 rad error in stance, 0.3 in swing
    qd = np.zeros((steps, 4))
    kp, kd = np.full((steps, 4), 20.0), np.full((steps, 4), 0.5)  # PD: 2 N·m in stance, 6 in swing
    tau_ff = np.where(np.repeat(stance, 2, axis=1), 6.0, 0.0)  # 6 N·m feed-forward in stance only
    rows = {(r["leg"], r["phase"]): r for r in joint_report(q_ref, q, qd, tau_ff, kp, kd, stance, leg_of_joints(JOINTS, LEGS), LEGS)}
    for leg in ("FL", "FR", "all"):
        st, sw = rows[(leg, "stance")], rows[(leg, "swing")]
        assert st["rms_q_err_rad"] == pytest.approx(0.1) and sw["rms_q_err_rad"] == pytest.approx(0.3)
        assert st["tau_ff_share"] == pytest.approx(6.0 / 8.0) and sw["tau_ff_share"] == 0.0
        assert st["mean_abs_tau_pd_Nm"] == pytest.approx(2.0)
    assert rows[("FL", "stance")]["samples"] == 4 and rows[("all", "stance")]["samples"] == 8


def test_damping_counts_in_the_pd_torque_and_an_empty_phase_is_nan():
    stance = np.ones((3, 1), dtype=bool)
    qd = np.full((3, 1), 2.0)  # Kd qd = 1 N·m, no position error
    rows = joint_report(np.zeros((3, 1)), np.zeros((3, 1)), qd, np.full((3, 1), 1.0), np.full((3, 1), 20.0),
                        np.full((3, 1), 0.5), stance, np.array([0]), ["FL"])
    st, sw = rows[0], rows[1]
    assert st["tau_ff_share"] == pytest.approx(0.5)
    assert sw["samples"] == 0 and np.isnan(sw["rms_q_err_rad"])


def test_the_feedforward_offset_is_reported_per_leg_beside_tau_ff():
    stance = np.array([[1, 0], [1, 1]], dtype=bool)
    offset = np.array([2.0, -4.0, 1.0, 3.0])  # per joint; the sign of the prior does not matter
    zeros = np.zeros((2, 4))
    rows = {(r["leg"], r["phase"]): r for r in joint_report(zeros, zeros, zeros, np.tile(offset, (2, 1)), zeros, zeros, stance,
                                                            leg_of_joints(JOINTS, LEGS), LEGS, tau_offset=offset)}
    assert rows[("FL", "stance")]["mean_abs_tau_offset_Nm"] == pytest.approx(3.0)
    assert rows[("FR", "stance")]["mean_abs_tau_offset_Nm"] == pytest.approx(2.0)
    assert rows[("all", "stance")]["mean_abs_tau_offset_Nm"] == pytest.approx((2 + 4) * 2 / 6 + (1 + 3) / 6)
    assert rows[("FL", "stance")]["mean_abs_tau_ff_Nm"] == rows[("FL", "stance")]["mean_abs_tau_offset_Nm"]  # the policy adds nothing
    assert np.isnan(rows[("FL", "swing")]["mean_abs_tau_offset_Nm"]) and rows[("FR", "swing")]["mean_abs_tau_offset_Nm"] == 2.0
