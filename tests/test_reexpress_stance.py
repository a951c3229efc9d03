"""The re-expression of HFPLP's actions (tools/experiments/reexpress_stance.py): the same torque at the assumed
gains, less of the PD error, and a walk that is the same step for step."""

import csv

import pytest
import torch

from hfplp_newton.deploy import reexpress_targets

from .conftest import load_experiment

reexpress = load_experiment("reexpress_stance")


def _torque(q_ref, tau_ff, q_now, kp):
    return tau_ff + kp * (q_ref - q_now)


def test_the_torque_is_the_same_at_the_assumed_gains_and_moves_by_alpha_elsewhere():
    gen = torch.Generator().manual_seed(0)
    q_ref, tau_ff, q, q_now = (torch.randn(5, 12, generator=gen) for _ in range(4))
    kp0 = torch.full((5, 12), 20.0)
    for alpha in (1.0, 0.5, 0.25, 0.0):
        q_ref2, tau_ff2 = reexpress_targets(q_ref, tau_ff, q, alpha, kp0)
        torch.testing.assert_close((q_ref2 - q), alpha * (q_ref - q))  # alpha of the error is left
        torch.testing.assert_close(_torque(q_ref2, tau_ff2, q_now, kp0), _torque(q_ref, tau_ff, q_now, kp0))
        kp = torch.full((5, 12), 35.0)  # another joint: the torque moves by (Kp - Kp0) alpha e, not (Kp - Kp0) e
        moved = _torque(q_ref2, tau_ff2, q_now, kp) - _torque(q_ref2, tau_ff2, q_now, kp0)
        torch.testing.assert_close(moved, (kp - kp0) * (q_ref2 - q_now))
        torch.testing.assert_close(moved - (kp - kp0) * (q_ref - q_now), (kp - kp0) * (alpha - 1) * (q_ref - q))


@pytest.mark.parametrize("text, message", [("1,x", "'x' is not a number"), ("1,1.5", "outside"), ("0.5,0.5", "twice")])
def test_a_bad_fraction_is_named(text, message):
    with pytest.raises(ValueError, match=message):
        reexpress.parse_fractions(text, "alphas", 0.0, 1.0)


def test_the_reexpressed_walk_is_the_same_with_less_pd_error(tiny_hfplp_run, tmp_path):
    out = tmp_path / "r.csv"
    assert reexpress.main([str(out), tiny_hfplp_run, "--alphas", "1,0.25", "--kps", "20", "--num-envs", "2",
                           "--seconds", "1.0", "--settle", "0.2"]) == 0  # fmt: skip
    full, quarter = list(csv.DictReader(open(out)))
    assert float(quarter["vel_tracking_error_mps"]) == pytest.approx(float(full["vel_tracking_error_mps"]), abs=1e-5)
    assert float(quarter["speed_mps"]) == pytest.approx(float(full["speed_mps"]), abs=1e-5)
    assert float(quarter["stance_rms_q_err_rad"]) < float(full["stance_rms_q_err_rad"])


def test_a_position_policy_gets_a_feed_forward_torque_that_does_not_pile_up(tmp_path):
    """DreamWaQ's actuator has no tau_ff action: the shift is made afresh each step (the same walk at alpha < 1)."""
    from hfplp_newton.tools.train import parse_args, train

    from .conftest import TINY_TRAIN

    summary, _ = train(parse_args(["--task", "dreamwaq", "--logdir", str(tmp_path / "logs"), *TINY_TRAIN]))
    out = tmp_path / "r.csv"
    assert reexpress.main([str(out), summary["run_dir"], "--alphas", "1,0.25", "--kps", "20", "--num-envs", "2",
                           "--seconds", "1.0", "--settle", "0.2"]) == 0  # fmt: skip
    full, quarter = list(csv.DictReader(open(out)))
    assert float(quarter["vel_tracking_error_mps"]) == pytest.approx(float(full["vel_tracking_error_mps"]), abs=1e-5)
    assert quarter["falls"] == full["falls"]
