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


def test_a_phase_counts_only_from_its_start_to_its_end():
    from hfplp_newton.evaluation.joint_report import phase_position

    in_phase = np.array([0, 1, 1, 1, 0, 1, 1, 0, 1, 0, 1], dtype=bool).reshape(-1, 1, 1)
    valid = np.ones((11, 1), dtype=bool)
    valid[9:] = False  # a fall at step 9: the one-sample phase at 8 is cut, the one at 10 is not counted
    pos = phase_position(in_phase, valid)[:, 0, 0]
    assert pos[1:4] == pytest.approx([1 / 6, 3 / 6, 5 / 6])
    assert pos[5:7] == pytest.approx([0.25, 0.75])
    assert np.isnan(pos[[0, 4, 7, 8, 9, 10]]).all()
    first = phase_position(np.array([1, 1, 0], dtype=bool).reshape(-1, 1, 1), np.ones((3, 1), dtype=bool))
    assert np.isnan(first).all()  # cut by the rollout's start


def test_the_stance_error_splits_into_a_stride_locked_part_and_a_residual():
    profile = np.array([0.1, 0.2, 0.3, 0.2, 0.1])  # the same error at each point of every stance
    strides, swing = 6, 3
    err, stance = [], []
    for k in range(strides):
        noise = 0.05 if k % 2 else -0.05  # averages out over strides at each point of the phase
        err += [*(profile + noise), *np.zeros(swing)]
        stance += [1] * len(profile) + [0] * swing
    err = np.array([0.0, *err, 0.0])  # a swing sample first and last: every stance is complete
    stance = np.array([0, *stance, 0], dtype=bool)
    q_ref = np.stack([err, err], axis=1)  # the same error at two joints of one leg
    zeros = np.zeros_like(q_ref)
    rows = {(r["joint"], r["phase"]): r for r in joint_report(q_ref, zeros, zeros, zeros, zeros, zeros, stance[:, None],
                                                              np.array([0, 0]), ["FL"], joint_type=["hip", "thigh"])}
    st = rows[("all", "stance")]
    assert st["phase_locked_rms_rad"] == pytest.approx(np.sqrt(np.mean(profile ** 2)))
    assert st["residual_rms_rad"] == pytest.approx(0.05)
    assert st["phase_locked_rms_rad"] ** 2 + st["residual_rms_rad"] ** 2 == pytest.approx(st["rms_q_err_rad"] ** 2)
    assert rows[("hip", "stance")]["samples"] == rows[("thigh", "stance")]["samples"] == strides * len(profile)
    assert rows[("all", "swing")]["phase_locked_rms_rad"] == 0.0


def test_joint_types_drop_the_leg_prefix_and_the_joint_suffix():
    from hfplp_newton.evaluation.joint_report import joint_types

    assert joint_types(["FL_hip_joint", "FL_calf_joint", "RR_thigh_joint"], ["FL", "RR"]) == ["hip", "calf", "thigh"]


def test_the_stance_row_is_found_in_old_and_new_reports():
    from hfplp_newton.evaluation.joint_report import stance_row

    old = [{"leg": "all", "phase": "stance", "rms_q_err_rad": "0.2"}, {"leg": "FL", "phase": "stance"}]
    new = [{"leg": "all", "joint": "hip", "phase": "stance"}, {"leg": "all", "joint": "all", "phase": "stance", "rms_q_err_rad": "0.1"}]
    assert stance_row(old)["rms_q_err_rad"] == "0.2" and stance_row(new)["rms_q_err_rad"] == "0.1"
    with pytest.raises(ValueError, match="has 0"):
        stance_row(new[:1], "joints.csv")


def test_a_q_ref_running_ahead_of_the_motion_is_measured_as_a_lead():
    t = np.linspace(0.0, 2.0, 201)
    qd = np.cos(2 * np.pi * t)[:, None]  # rad/s
    offset = np.where(np.arange(201) % 2, 0.01, -0.01)[:, None]  # independent of qd
    q_ref = 0.1 * qd + 0.3 + offset  # 0.1 s ahead of the motion, on a constant offset
    zeros = np.zeros_like(qd)
    st = joint_report(q_ref, zeros, qd, zeros, zeros, zeros, np.ones((201, 1), dtype=bool), np.array([0]), ["FL"])[0]
    assert st["lead_s"] == pytest.approx(0.1, abs=1e-3)
    explained = np.var(0.1 * qd) / np.var(q_ref)
    assert st["lead_r2"] == pytest.approx(explained, abs=5e-3) and 0.9 < st["lead_r2"] < 1.0
    still = joint_report(q_ref, zeros, zeros, zeros, zeros, zeros, np.ones((201, 1), dtype=bool), np.array([0]), ["FL"])[0]
    assert np.isnan(still["lead_s"])  # a joint that does not move has no lead
