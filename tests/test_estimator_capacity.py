"""The estimator-capacity tool (tools/experiments/estimator_capacity.py): the histories it builds are the env's,
and its fit learns what the observation carries."""

import os

import numpy as np
import pytest

from .conftest import load_experiment

estimator_capacity = load_experiment("estimator_capacity")


def test_a_history_holds_the_last_frames_oldest_first_and_starts_fresh_at_a_reset():
    frames = np.arange(6, dtype=float).reshape(6, 1, 1) + 10.0 * np.arange(2).reshape(1, 2, 1)  # 6 steps, 2 envs
    fresh = np.zeros((6, 2), dtype=bool)
    fresh[0] = True
    fresh[3, 1] = True  # env 1 starts a new episode at step 3
    h = estimator_capacity.histories(frames, fresh, 3)
    assert h.shape == (6, 2, 3)
    np.testing.assert_array_equal(h[0, 0], [0, 0, 0])  # before the start: the first frame
    np.testing.assert_array_equal(h[4, 0], [2, 3, 4])
    np.testing.assert_array_equal(h[3, 1], [13, 13, 13])
    np.testing.assert_array_equal(h[5, 1], [13, 14, 15])


def test_the_history_of_a_rollout_is_the_policy_observation(tiny_variants):
    data = estimator_capacity.collect(tiny_variants["DreamWaQ-FT"], ["env.num_envs=2"], 12, cenet=True)
    from hfplp_newton.config import load_task

    length = load_task("dreamwaq").env.observations.history_length
    assert data["cenet"].shape == data["velocity"].shape == (12, 2, 3)
    h = estimator_capacity.histories(data["noisy"], data["fresh"], length)
    assert h.shape[-1] == length * data["noisy"].shape[-1]


def test_the_fit_learns_a_velocity_the_frames_carry():
    rng = np.random.default_rng(0)
    x = rng.normal(size=(4000, 6)).astype(np.float32)
    y = np.stack([x[:, 0] - 0.5 * x[:, 3], x[:, 1] * x[:, 2], np.zeros(4000)], axis=1)
    estimate = estimator_capacity.fit_estimator(x[:3000], y[:3000], epochs=20, seed=0)
    err = estimate(x[3000:]) - y[3000:]
    assert np.sqrt((err[:, 0] ** 2).mean()) < 0.1 * y[:, 0].std()  # far better than the mean
    assert np.sqrt((err[:, 1] ** 2).mean()) < 0.5 * y[:, 1].std()


@pytest.mark.parametrize("model", ["cenet", "cenet_detached"])
def test_the_offline_cenet_learns_a_velocity_the_frames_carry(model):
    rng = np.random.default_rng(0)
    x = rng.normal(size=(4000, 10)).astype(np.float32)
    y = np.stack([x[:, 0] - 0.5 * x[:, 3], 0.5 * x[:, 1], np.zeros(4000)], axis=1).astype(np.float32)
    next_frame = (x[:, :5] * 0.9).astype(np.float32)
    estimate = estimator_capacity.fit_model(model, x[:3000], y[:3000], next_frame[:3000], epochs=30, seed=0)
    err = estimate(x[3000:]) - y[3000:]
    assert np.sqrt((err[:, 0] ** 2).mean()) < 0.3 * y[:, 0].std()


def test_rollouts_survive_a_round_trip(tmp_path):
    trained = {"noisy": np.ones((3, 2, 4)), "fresh": np.zeros((3, 2), dtype=bool)}
    flats = {2.0: {"velocity": np.full((3, 2, 3), 0.5)}, 0.0: {"velocity": np.zeros((3, 2, 3))}}
    path = str(tmp_path / "r.npz")
    estimator_capacity.save_rollouts(path, trained, flats)
    back, back_flats = estimator_capacity.load_rollouts(path)
    assert list(back_flats) == [0.0, 2.0]
    np.testing.assert_array_equal(back["noisy"], trained["noisy"])
    assert back["fresh"].dtype == bool
    np.testing.assert_array_equal(back_flats[2.0]["velocity"], flats[2.0]["velocity"])


def test_bad_arguments_are_refused_by_name(tmp_path, capsys):
    out = str(tmp_path / "c.csv")
    for argv, needle in ((["--histories", "5,0"], "got '5,0'"), (["--histories", "x"], "got 'x'"),
                         (["--steps", "100"], "--steps must be above 100, got 100"), (["--envs", "0"], "--envs must be at least 1"),
                         (["--damping", "-1"], "got '-1'"), (["--models", "mlp,gru"], "got 'mlp,gru'"),
                         (["--frames", "raw"], "got 'raw'")):
        with pytest.raises(SystemExit):
            estimator_capacity.main([*argv, out, str(tmp_path)])
        assert needle in capsys.readouterr().err
    assert estimator_capacity.main([out, str(tmp_path / "missing")]) == 2
    assert not os.path.exists(out)


def test_a_bad_rollout_override_is_named_in_one_line(tiny_variants, tmp_path, capsys):
    from .conftest import assert_one_error_line

    out = tmp_path / "c.csv"
    code = estimator_capacity.main(["--set", "env.commands.lin_vel_q=[1,2]", str(out), tiny_variants["DreamWaQ-FT"]])
    assert code == 2 and not out.exists()
    assert_one_error_line(capsys, "estimator_capacity.py", "'env.commands.lin_vel_q'")
