"""tools/experiments/training_ledger.py: what a table of runs cost, and which are at their plateau."""

import json

import numpy as np
import pytest

from .conftest import assert_one_error_line, load_experiment

ledger = load_experiment("training_ledger")


def write_run(path, num_envs, steps, columns):
    path.mkdir(parents=True)
    (path / "config.json").write_text(json.dumps({"env": {"num_envs": num_envs}, "train": {"num_steps_per_env": steps}}))
    names = list(columns)
    lines = [",".join(["iteration", *names])] + [
        ",".join([str(k), *(repr(float(columns[n][k])) for n in names)]) for k in range(len(columns[names[0]]))]
    (path / "progress.csv").write_text("\n".join(lines) + "\n")
    return path


def test_a_run_costs_its_env_steps_over_its_training_time_and_reports_where_it_levels_off(tmp_path):
    i = np.arange(600)
    wall = 0.5 * (i + 1)  # 300 s for 600 iterations
    # stage 2: a force ramp to 100, then the terrain level and the reward both settle (the reward lower)
    stage2 = write_run(tmp_path / "s2", 1024, 12, {
        "wall_time_s": wall, "disturbance_scale": np.minimum(i / 100.0, 1.0),
        "terrain_level": 2.0 - 0.5 * np.exp(-np.maximum(i - 100, 0) / 30.0),
        "mean_reward": 9.0 + 3.0 * np.exp(-np.maximum(i - 100, 0) / 40.0)})
    row = ledger.ledger_row("s2", str(stage2), window=1)
    assert (row["iterations"], row["env_steps_m"], row["training_s"]) == (600, round(600 * 1024 * 12 / 1e6, 1), 300.0)
    assert row["env_steps_per_s"] == round(600 * 1024 * 12 / 300.0)
    from hfplp_newton.tools.curves import joint_plateau
    columns = {"mean_reward": 9.0 + 3.0 * np.exp(-np.maximum(i - 100, 0) / 40.0),
               "terrain_level": 2.0 - 0.5 * np.exp(-np.maximum(i - 100, 0) / 30.0)}
    assert row["plateau_iteration"] == joint_plateau(columns, 1, 100)[0] > 100
    assert row["plateau_s"] == wall[row["plateau_iteration"]]
    # a run still climbing has none, and says which curve moves (without the rule's tolerance)
    climbing = write_run(tmp_path / "up", 1024, 12, {
        "wall_time_s": wall, "disturbance_scale": np.minimum(i / 100.0, 1.0), "terrain_level": 1.0 + i / 600.0,
        "mean_reward": 9.0 + 3.0 * np.exp(-np.maximum(i - 100, 0) / 40.0)})
    up = ledger.ledger_row("up", str(climbing), window=1)
    assert up["plateau_iteration"] is None and up["plateau_note"].startswith("terrain_level: still rising")
    assert "a plateau allows" not in up["plateau_note"]
    # stage 1 (no ramp): the reward's plateau alone
    stage1 = write_run(tmp_path / "s1", 4096, 24, {"wall_time_s": wall, "mean_reward": 1.0 - np.exp(-i / 50.0)})
    assert ledger.ledger_row("s1", str(stage1), window=1)["plateau_iteration"] is not None
    total = ledger.total_row([row, up])
    assert total["training_s"] == 600.0 and total["env_steps_m"] == 2 * row["env_steps_m"]
    assert total["plateau_note"] == "1 of 2 at their plateau"


def test_a_missing_file_gets_one_error_naming_the_run(tmp_path, capsys):
    (tmp_path / "run").mkdir()
    (tmp_path / "run" / "config.json").write_text("{}")
    assert ledger.main([str(tmp_path / "l.md"), f"A={tmp_path / 'run'}"]) == 2
    assert_one_error_line(capsys, "training_ledger", "no progress.csv")
    assert ledger.main([str(tmp_path / "l.md"), "A"]) == 2
    assert_one_error_line(capsys, "training_ledger", "'A'")
    with pytest.raises(FileNotFoundError, match="no config.json"):
        ledger.ledger_row("B", str(tmp_path))
