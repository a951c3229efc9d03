"""The per-rollout episode bookkeeping (hfplp_newton.rl.episode_log) against rsl-rl's per-step one."""

import pytest
import torch
from rsl_rl.utils.logger import Logger

from hfplp_newton.rl.episode_log import RolloutEpisodeLogger, log_episodes_per_rollout

STEPS, ENVS = 6, 7


def _logger(steps_per_env: int = STEPS) -> Logger:
    logger = Logger(None, {"algorithm": {}, "num_steps_per_env": steps_per_env}, {}, ENVS, False, 1, 0, "cpu")
    logger.writer = object()  # rsl-rl keeps its books only with a writer
    return logger


def _feed(logger: Logger, rollouts: int, seed: int = 0) -> None:
    gen = torch.Generator().manual_seed(seed)
    for _ in range(rollouts * STEPS):
        rewards = torch.randn(ENVS, generator=gen)
        dones = (torch.rand(ENVS, generator=gen) < 0.3).long()
        logger.process_env_step(rewards, dones, {"log": {"x": rewards.mean()}})


def test_a_rollout_ends_with_the_same_episodes_in_the_same_order_as_rsl_rls():
    """Over 40 rollouts (some 350 ended episodes: the deques' 100 newest are compared), with episodes ending at every
    step, the two loggers hold the same returns and lengths, in the same order, and the same running sums."""
    plain, ours = _logger(), log_episodes_per_rollout(_logger())
    assert isinstance(ours, RolloutEpisodeLogger)
    for rollout in range(40):
        _feed(plain, 1, seed=rollout)
        _feed(ours, 1, seed=rollout)
        assert list(ours.rewbuffer) == list(plain.rewbuffer)
        assert list(ours.lenbuffer) == list(plain.lenbuffer)
        torch.testing.assert_close(ours.cur_reward_sum, plain.cur_reward_sum)
        torch.testing.assert_close(ours.cur_episode_length, plain.cur_episode_length)
    assert len(plain.rewbuffer) == 100 and len(plain.ep_extras) == len(ours.ep_extras) == 40 * STEPS


def test_only_a_rollouts_last_step_reads_the_device(monkeypatch):
    """The steps before a rollout's last move nothing to the host: no ``nonzero``, ``.cpu()``, ``.tolist()``,
    ``.item()`` or truth test of a tensor. The last step does (once), and the episodes then arrive."""
    ours = log_episodes_per_rollout(_logger())
    reads = []

    def counted(name, original):
        def read(self, *args, **kwargs):
            reads.append(name)
            return original(self, *args, **kwargs)
        return read

    for name in ("nonzero", "cpu", "tolist", "item", "__bool__"):
        monkeypatch.setattr(torch.Tensor, name, counted(name, getattr(torch.Tensor, name)))
    ones = torch.ones(ENVS, dtype=torch.long)
    for _ in range(STEPS - 1):
        ours.process_env_step(torch.ones(ENVS), ones, {})
    assert reads == [] and len(ours.rewbuffer) == 0
    ours.process_env_step(torch.ones(ENVS), ones, {})
    assert reads and list(ours.lenbuffer) == [1.0] * (ENVS * STEPS)


def test_only_rsl_rls_own_logger_is_adopted():
    ours = log_episodes_per_rollout(_logger())
    with pytest.raises(TypeError, match="RolloutEpisodeLogger"):
        log_episodes_per_rollout(ours)


def test_a_training_run_logs_the_same_rewards_and_episode_lengths_either_way(tmp_path):
    """``train.episode_log_per_rollout`` on and off: the same seeded CPU run, the same progress.csv (episodes of 0.1 s,
    so several end in every rollout)."""
    from hfplp_newton.rl.logging import read_progress
    from hfplp_newton.tools.train import parse_args, train

    from .conftest import TINY_TRAIN

    def run(name, on):
        summary, runner = train(parse_args([
            "--task", "hfplp", "--logdir", str(tmp_path / name), "--seed", "5", *TINY_TRAIN, "--max-iterations", "3",
            "--set", "env.terminations.episode_length_s=0.1", "--set", f"train.episode_log_per_rollout={on}"]))
        assert isinstance(runner.logger, RolloutEpisodeLogger) == (on == "true")
        assert runner.env.env.log_counts_in_extras == (on == "true")  # the graphed step's log waits for the logger
        return read_progress(f"{summary['run_dir']}/progress.csv")

    ours, plain = run("rollout", "true"), run("step", "false")
    assert len(ours) == len(plain) == 3
    for a, b in zip(ours, plain):
        assert a["mean_episode_length"] == b["mean_episode_length"] and a["mean_reward"] == b["mean_reward"]
    assert 0 < ours[-1]["mean_episode_length"] <= 5


def _aggregated(ep_extras: list[dict]) -> dict[str, list[float]]:
    """What rsl-rl's ``Logger.log`` averages per key: every step's value, in step order (empty logs add nothing)."""
    keys = dict.fromkeys(k for info in ep_extras for k in info)
    return {k: [float(info[k]) for info in ep_extras if k in info] for k in keys}


def test_the_env_logs_are_kept_where_their_count_is_above_zero_in_step_order():
    """Graphed steps bring every log with its device-side episode count; eager ones (a capacity check, the warm-up)
    bring their log as rsl-rl's env step does. After each rollout the kept logs are rsl-rl's, in the same order."""
    plain, ours = _logger(), log_episodes_per_rollout(_logger())
    gen = torch.Generator().manual_seed(3)
    for step in range(5 * STEPS):
        count = int(torch.randint(0, 3, (), generator=gen))
        log = {"Episode_Reward/x": torch.rand((), generator=gen), "Metrics/fall_rate": torch.rand((), generator=gen)}
        rewards, dones = torch.zeros(ENVS), torch.zeros(ENVS, dtype=torch.long)
        if step % 4 == 3:  # an eager step: its log is empty unless episodes ended (or it carries a capacity count)
            eager = {**log, "Metrics/contact_overflows": torch.tensor(0.0)} if step % 8 == 7 else (log if count else {})
            plain.process_env_step(rewards, dones, {"log": eager})
            ours.process_env_step(rewards, dones, {"log": eager})
        else:
            plain.process_env_step(rewards, dones, {"log": log if count else {}})
            ours.process_env_step(rewards, dones, {"log": log, "log_counts": torch.tensor(count)})
        if (step + 1) % STEPS == 0:
            assert _aggregated(ours.ep_extras) == _aggregated(plain.ep_extras)
    kept = _aggregated(ours.ep_extras)
    assert 0 < len(kept["Episode_Reward/x"]) < 5 * STEPS and len(kept["Metrics/contact_overflows"]) > 0
