"""progress.csv: one row per iteration from rsl-rl's scalars, with a column per reward term."""

import io
import math
import os

from hfplp_newton.rl.logging import PROGRESS_COLUMNS, ProgressLogWriter, read_progress


def _log_iteration(writer, it, terms):
    """The scalars in the order rsl-rl's Logger.log writes them: episode infos first, Train/* last."""
    for name, value in terms.items():
        writer.add_scalar(f"Episode_Reward/{name}", value, it)
    writer.add_scalar("Perf/total_fps", 1000.0, it)
    writer.add_scalar("Train/mean_reward", 2.0 + it, it)
    writer.add_scalar("Train/mean_episode_length", 100.0, it)


def test_reward_terms_get_columns_of_their_own(tmp_path):
    writer = ProgressLogWriter(str(tmp_path), total_iterations=3, tensorboard=False, stream=io.StringIO())
    _log_iteration(writer, 0, {"tracking_lin_vel": 0.8, "smoothness": -1.2})
    _log_iteration(writer, 1, {})  # no episode ended: the term cells stay empty
    _log_iteration(writer, 2, {"tracking_lin_vel": 0.9, "smoothness": -1.0, "joint_tracking": -0.4})
    writer.stop()
    path = os.path.join(tmp_path, "progress.csv")
    with open(path) as f:
        header = f.readline().strip().split(",")
    # the fixed columns first, then the terms in the order first logged (a late term widens the header)
    assert header == [*PROGRESS_COLUMNS, "reward_tracking_lin_vel", "reward_smoothness", "reward_joint_tracking"]
    rows = read_progress(path)
    assert [r["mean_reward"] for r in rows] == [2.0, 3.0, 4.0]
    assert rows[0]["reward_smoothness"] == -1.2 and math.isnan(rows[0]["reward_joint_tracking"])
    assert math.isnan(rows[1]["reward_tracking_lin_vel"])
    assert rows[2]["reward_joint_tracking"] == -0.4

    # a resumed run keeps the term columns and appends to them
    resumed = ProgressLogWriter(str(tmp_path), total_iterations=4, tensorboard=False, stream=io.StringIO())
    _log_iteration(resumed, 3, {"smoothness": -0.7})
    resumed.stop()
    rows = read_progress(path)
    assert len(rows) == 4 and rows[3]["reward_smoothness"] == -0.7 and rows[2]["reward_tracking_lin_vel"] == 0.9
