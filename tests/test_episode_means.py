"""hfplp_newton.mdp.episode_means: each entry is a mean over the episodes that ended, the others left out."""

from types import SimpleNamespace

import torch

from hfplp_newton.mdp.episode_means import episode_means


def _env(curriculum=False):
    cfg = SimpleNamespace(terminations=SimpleNamespace(episode_length_s=20.0),
                          commands=SimpleNamespace(curriculum=curriculum),
                          disturbance=SimpleNamespace(curriculum_steps=0))
    return SimpleNamespace(
        cfg=cfg, curriculum=None,
        episode_sums={"tracking": torch.tensor([2.0, 4.0, 100.0, 6.0])},
        episode_steps=torch.tensor([10, 20, 5, 0]),
        episode_vel_error=torch.tensor([1.0, 4.0, 50.0, 3.0]),
        terminated=torch.tensor([True, False, True, True]),
        time_out_buf=torch.tensor([False, False, False, True]),
        non_finite=torch.tensor([False, False, True, False]),
        commands_manager=SimpleNamespace(lin_vel_x_bounds=torch.tensor([-1.0, 1.5])),
        reward_ramp=SimpleNamespace(names=["joint_tracking"], scale=torch.tensor([0.25])))


def test_the_means_cover_only_the_episodes_that_ended():
    env = _env()
    done = torch.tensor([True, True, False, True])  # env 2 runs on: its large sums must not count
    log = episode_means(env, done, 3)
    assert torch.isclose(log["Episode_Reward/tracking"], torch.tensor((2 + 4 + 6) / 3 / 20.0))
    # per-step error averaged per episode (an episode of 0 steps counts as 1), then over the episodes
    assert torch.isclose(log["Metrics/vel_tracking_error"], torch.tensor((1 / 10 + 4 / 20 + 3 / 1) / 3))
    # a time-out is not a fall, and env 2's non-finite world has not ended
    assert torch.isclose(log["Metrics/fall_rate"], torch.tensor(1 / 3))
    assert log["Episode_Termination/non_finite"] == 0
    assert torch.isclose(log["Curriculum/weight_scale_joint_tracking"], torch.tensor(0.25))
    assert "Curriculum/max_command_x" not in log and "Curriculum/terrain_level" not in log


def test_a_device_side_count_gives_the_same_means_and_the_command_curriculum_is_logged():
    env = _env(curriculum=True)
    done = torch.tensor([True, True, False, True])
    by_int, by_tensor = episode_means(env, done, 3), episode_means(env, done, done.sum())
    assert by_int.keys() == by_tensor.keys()
    for key in by_int:
        assert torch.isclose(by_int[key], by_tensor[key]), key
    assert by_int["Curriculum/max_command_x"] == 1.5
