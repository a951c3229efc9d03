"""Evaluation metrics on hand-made trajectories."""

import numpy as np
import pytest

from hfplp_newton.evaluation.metrics import absolute_tracking_error, lateral_displacement, rmse, success_rate


def test_ate_is_mean_planar_error():
    steps, trials = 4, 2
    v_cmd = np.zeros((steps, trials, 3))
    v_cmd[..., 0] = 1.0
    v = np.zeros((steps, trials, 3))
    v[:, 0, 0] = 1.0  # trial 0 tracks perfectly
    v[:, 1, 0] = 0.7  # trial 1 is 0.3 m/s slow and drifts 0.4 m/s sideways: |(0.3, 0.4)| = 0.5
    v[:, 1, 1] = 0.4
    v[..., 2] = 5.0  # yaw rate column is ignored
    np.testing.assert_allclose(absolute_tracking_error(v_cmd, v), [0.0, 0.5])
    alive = np.ones((steps, trials), bool)
    alive[2:, 1] = False
    v[2:, 1, 0] = -10.0  # after the fall: excluded
    np.testing.assert_allclose(absolute_tracking_error(v_cmd, v, alive), [0.0, 0.5])


def test_success_rate():
    assert success_rate([False, False, True, False, True]) == pytest.approx(0.6)
    with pytest.raises(ValueError):
        success_rate([])


def test_lateral_displacement_from_commanded_line():
    t = np.linspace(0, 1, 11)
    # walking along +x from (1, 2) with a sideways bump of 0.3 m; second trial walks along +y and drifts -0.2 in x
    p0 = np.stack([1 + t, 2 + 0.3 * np.sin(np.pi * t)], -1)
    p1 = np.stack([-0.2 * t, t], -1)
    positions = np.stack([p0, p1], axis=1)
    ld = lateral_displacement(positions, np.array([[1.0, 2.0], [0.0, 0.0]]), np.array([[2.0, 0.0], [0.0, 1.0]]))
    np.testing.assert_allclose(ld, [0.3, 0.2], atol=1e-12)


def test_rmse():
    assert rmse(np.array([1.0, -1.0]), np.zeros(2)) == pytest.approx(1.0)
