"""tools/experiments/speed_feedback.py: a run folder with the speed loop, which the project's tools load like any run."""

import os

import torch

from hfplp_newton.deploy import ODOMETRY_ACTOR_GROUPS, reads_stance_odometry
from hfplp_newton.rl.policy import load_run_config
from hfplp_newton.rl.runner import load_checkpoint

from .conftest import assert_one_error_line, load_experiment

speed_feedback = load_experiment("speed_feedback")


def test_a_plain_run_gets_the_odometry_and_the_loop_in_a_folder_of_its_own(tiny_hfplp_run, tmp_path, capsys):
    dst = str(tmp_path / "looped")
    assert speed_feedback.main([tiny_hfplp_run, dst, "--gain", "1"]) == 0
    cfg, ckpt = load_run_config(dst)
    assert cfg.train.obs_groups["actor"] == ODOMETRY_ACTOR_GROUPS and reads_stance_odometry(cfg)  # its export asks for it
    assert cfg.train.speed_feedback_gain == 1.0
    data = load_checkpoint(ckpt, "cpu")
    assert "optimizer_state_dict" not in data and os.path.isfile(os.path.join(dst, "progress.csv"))
    _, plain_ckpt = load_run_config(tiny_hfplp_run)
    before = load_checkpoint(plain_ckpt, "cpu")["actor_state_dict"]["mlp.0.weight"]
    after = data["actor_state_dict"]["mlp.0.weight"]
    assert after.shape[1] == before.shape[1] + 3
    assert after[:, -1].abs().max() == 0 and after[:, -3].abs().max() > 0  # v_x looped, v_z (unmeasured by c) not
    # a second write into the same folder is refused, the first kept
    assert speed_feedback.main([tiny_hfplp_run, dst, "--gain", "2"]) == 2
    assert_one_error_line(capsys, "speed_feedback", "exists")
    assert torch.equal(load_checkpoint(ckpt, "cpu")["actor_state_dict"]["mlp.0.weight"], after)
    # and a folder that carries the loop is not given a second one
    assert speed_feedback.main([dst, str(tmp_path / "twice"), "--gain", "1"]) == 2
    assert_one_error_line(capsys, "speed_feedback", "carries a speed loop of gain 1 already")


def test_the_loop_can_fade_in_and_its_folder_and_export_carry_the_fade(tiny_hfplp_run, tmp_path, capsys):
    from hfplp_newton.deploy import DeploySpec
    from hfplp_newton.tools.export import export

    dst = str(tmp_path / "faded")
    assert speed_feedback.main([tiny_hfplp_run, dst, "--gain", "1", "--fade-in", "1.5"]) == 0
    assert "fade-in 1.5 s" in capsys.readouterr().out
    cfg, _ = load_run_config(dst)
    assert cfg.env.observations.odometry_fade_in_s == 1.5 and cfg.train.speed_feedback_gain == 1.0
    export(dst, str(tmp_path / "exported"), ["jit"])
    assert DeploySpec.load(str(tmp_path / "exported" / "deploy.json")).odometry_fade_in_s == 1.5
    assert speed_feedback.main([tiny_hfplp_run, str(tmp_path / "bad"), "--gain", "1", "--fade-in", "-1"]) == 2
    assert_one_error_line(capsys, "speed_feedback", "--fade-in must be a finite number of seconds >= 0, got -1")
    assert not os.path.exists(tmp_path / "bad")


def test_a_loop_on_v_x_alone_is_recorded_and_leaves_the_v_y_odometry_unread(tiny_hfplp_run, tmp_path, capsys):
    dst = str(tmp_path / "x_only")
    assert speed_feedback.main([tiny_hfplp_run, dst, "--gain", "1", "--axes", "x"]) == 0
    assert "gain 1 on x" in capsys.readouterr().out
    cfg, ckpt = load_run_config(dst)
    assert cfg.train.speed_feedback_axes == "x" and cfg.train.speed_feedback_gain == 1.0
    weight = load_checkpoint(ckpt, "cpu")["actor_state_dict"]["mlp.0.weight"]
    assert weight[:, -3].abs().max() > 0 and weight[:, -2].abs().max() == 0  # v_x looped, v_y's odometry unread
    assert speed_feedback.main([tiny_hfplp_run, str(tmp_path / "bad"), "--gain", "1", "--axes", "z"]) == 2
    assert_one_error_line(capsys, "speed_feedback", "axes must be one of ['xy', 'x', 'y'], got 'z'")
    assert not os.path.exists(tmp_path / "bad")
