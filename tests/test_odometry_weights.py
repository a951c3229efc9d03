"""tools/experiments/odometry_weights.py: the odometry input's weight against the history's, from a first layer."""

import os

import pytest
import torch

from .conftest import assert_one_error_line, load_experiment

weights = load_experiment("odometry_weights")


def test_a_hand_made_first_layer_gives_its_shares():
    # 2 history steps of 4 inputs (the command's v_x in column 1 of each), then the 3 odometry inputs
    w = torch.zeros(2, 11)
    w[:, :8] = 0.5                       # every history weight 0.5: mean |w| 0.5
    w[:, 1] = torch.tensor([3.0, 4.0])   # command v_x of step 0: column norm 5
    w[:, 5] = torch.tensor([0.0, -5.0])  # of step 1: 5, summed 10 (at scale 2: 20)
    w[:, 8] = torch.tensor([0.6, -0.8])  # odometry v_x: norm 1
    w[:, 9:] = -0.1
    r = weights.input_weights(w, history_length=2, command_column=1, command_scale=2.0)
    history = (0.5 * 12 + 3.0 + 4.0 + 0.0 + 5.0) / 16
    assert r["history_mean_abs"] == pytest.approx(history)
    assert r["odometry_mean_abs"] == pytest.approx((0.6 + 0.8 + 4 * 0.1) / 6)
    assert r["odometry_share"] == pytest.approx(r["odometry_mean_abs"] / history)
    assert (r["odometry_vx_norm"], r["command_vx_norm"]) == pytest.approx((1.0, 20.0))
    assert r["vx_norm_ratio"] == pytest.approx(0.05)


@pytest.mark.parametrize("shape, history, column, message", [
    ((4, 12), 2, 1, "not 2 history steps"),  # 9 history inputs: not a whole number of steps
    ((4, 11), 2, 4, "outside a history step of 4"),
])
def test_a_layer_that_is_not_history_and_odometry_is_refused(shape, history, column, message):
    with pytest.raises(ValueError, match=message):
        weights.input_weights(torch.zeros(shape), history, column, 1.0)


def test_a_checkpoint_without_the_odometry_input_is_one_clear_error(capsys):
    split = os.path.join(os.path.dirname(__file__), "..", "checkpoints", "hfplp_rough_split")
    assert weights.main([split]) == 2
    assert_one_error_line(capsys, "odometry_weights", "reads ['policy'], not ['policy', 'odometry']")
