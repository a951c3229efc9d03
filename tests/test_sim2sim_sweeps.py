"""The sweeps table of tools/experiments/sim2sim_sweeps.py: ``--only`` runs some checkpoints again and keeps the rows
of the others from the table already written."""

import pytest

from hfplp_newton.evaluation.common import save_csv

from .conftest import load_experiment

sweeps = load_experiment("sim2sim_sweeps")


def test_only_keeps_the_other_checkpoints_rows_as_numbers(tmp_path):
    table = tmp_path / "sweeps.csv"
    save_csv(str(table), [
        {"variant": "HFPLP", "checkpoint": "hfplp_rough", "sweep": "payload", "value": 5.0, "vel_tracking_error_mps": 0.2,
         "fell": 0, "fell_at_s": "", "torque_limit_share": 0.0, "distance_m": 7.5},
        {"variant": "HFPLP-DAAC", "checkpoint": "hfplp_daac_rough", "sweep": "push", "value": 80.0,
         "vel_tracking_error_mps": 0.4, "fell": 1, "fell_at_s": 3.4, "torque_limit_share": 0.01, "distance_m": 2.0},
    ])
    rows = sweeps.kept_rows(str(table), ["hfplp_daac_rough"])
    assert [r["checkpoint"] for r in rows] == ["hfplp_rough"]
    assert rows[0]["value"] == 5.0 and rows[0]["fell"] == 0 and rows[0]["fell_at_s"] == ""
    # written back as a fresh sweep writes them: ``fell`` stays "0", not "0.0"
    save_csv(str(table), rows)
    assert table.read_text().splitlines()[1].split(",")[5] == "0"
    # the rows run again may carry a column the kept ones predate: the table takes it, the kept rows' cells empty
    save_csv(str(table), rows + [{**rows[0], "checkpoint": "hfplp_daac_rough", "odometry_error_mps": 0.05}])
    again = table.read_text().splitlines()
    assert again[0].endswith(",odometry_error_mps") and again[1].endswith(",") and again[2].endswith(",0.05")


def test_only_names_an_unknown_checkpoint_and_a_missing_table(tmp_path):
    with pytest.raises(ValueError, match="'hfplp_nope'"):
        sweeps.kept_rows(str(tmp_path / "sweeps.csv"), ["hfplp_nope"])
    with pytest.raises(FileNotFoundError, match="without --only first"):
        sweeps.kept_rows(str(tmp_path / "sweeps.csv"), ["hfplp_rough"])


def test_the_sweeps_cover_every_committed_checkpoint():
    """Issue 21 item 5 runs the sweeps for every committed policy: a checkpoint folder added without its row here
    would be missing from the table and its figures."""
    import os

    root = os.path.join(os.path.dirname(__file__), "..", "checkpoints")
    folders = {d for d in os.listdir(root) if d != "unfinished" and os.path.isdir(os.path.join(root, d))
               and any(f.startswith("model_") and f.endswith(".pt") for f in os.listdir(os.path.join(root, d)))}
    assert folders - set(sweeps.CHECKPOINTS.values()) == set()
    assert set(sweeps.CHECKPOINTS.values()) - folders == set()  # and none it names is gone
