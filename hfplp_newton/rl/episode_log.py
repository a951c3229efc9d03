"""rsl-rl's episode bookkeeping with one host read per rollout instead of one per env step (issue 19).

rsl-rl's ``Logger.process_env_step`` finds the episodes that ended with ``nonzero`` and moves their returns and lengths
to the host at every env step: a device synchronization per step, so on a GPU the host cannot queue the next step's
policy pass and env-step graph while the current one runs. :class:`RolloutEpisodeLogger` keeps each step's ended
episodes on the device and moves a whole rollout's at its last step, in the same order, so ``rewbuffer`` and
``lenbuffer`` (the mean reward and episode length rsl-rl logs) hold exactly what rsl-rl's would.

The env's per-step ``log`` (episode means, which rsl-rl keeps only from steps where episodes ended) waits the same
way: a step that brings ``extras["log_counts"]`` (the graphed env step, ``LocomotionEnv.log_counts_in_extras``) is
kept at the rollout's end where that count is above 0, so ``ep_extras`` holds what rsl-rl's would, in step order.
"""

from __future__ import annotations

import torch
from rsl_rl.utils.logger import Logger

__all__ = ["RolloutEpisodeLogger", "log_episodes_per_rollout"]


class RolloutEpisodeLogger(Logger):
    """rsl-rl's :class:`~rsl_rl.utils.logger.Logger` whose ended episodes reach the host once per rollout.

    Made from rsl-rl's own logger by :func:`log_episodes_per_rollout`. With RND's intrinsic rewards it keeps rsl-rl's
    per-step bookkeeping.
    """

    _pending: list[tuple[torch.Tensor, torch.Tensor, torch.Tensor]]
    _pending_logs: list[tuple[dict, torch.Tensor | None]]

    def process_env_step(self, rewards, dones, extras, intrinsic_rewards=None) -> None:
        if intrinsic_rewards is not None:
            super().process_env_step(rewards, dones, extras, intrinsic_rewards)
            return
        if self.writer is None:
            return
        if "episode" in extras:
            self.ep_extras.append(extras["episode"])
        elif "log" in extras:  # kept in step order; one with a device-side count only where it is above 0
            self._pending_logs.append((extras["log"], extras.get("log_counts")))
        self.cur_reward_sum += rewards
        self.cur_episode_length += 1
        ended = dones.reshape(-1) > 0
        self._pending.append((ended, self.cur_reward_sum.clone(), self.cur_episode_length.clone()))
        self.cur_reward_sum.masked_fill_(ended, 0.0)
        self.cur_episode_length.masked_fill_(ended, 0.0)
        if len(self._pending) >= self.cfg["num_steps_per_env"]:
            self.flush_episodes()

    def flush_episodes(self) -> None:
        """Move the ended episodes held on the device to ``rewbuffer`` and ``lenbuffer``: step by step, and within a
        step by env index, as rsl-rl's ``nonzero`` orders them."""
        if self._pending_logs:
            counted = [c for _, c in self._pending_logs if c is not None]
            counts = iter(torch.stack(counted).cpu().tolist() if counted else [])
            self.ep_extras.extend(log for log, c in self._pending_logs if c is None or next(counts) > 0)
            self._pending_logs.clear()
        if not self._pending:
            return
        ended, returns, lengths = (torch.stack(parts) for parts in zip(*self._pending))
        self._pending.clear()
        self.rewbuffer.extend(returns[ended].cpu().tolist())  # row-major: step, then env index
        self.lenbuffer.extend(lengths[ended].cpu().tolist())

    def log(self, *args, **kwargs) -> None:
        self.flush_episodes()  # a rollout cut short (none in rsl-rl's loop) still counts
        super().log(*args, **kwargs)


def log_episodes_per_rollout(logger: Logger) -> RolloutEpisodeLogger:
    """Make rsl-rl's ``logger`` (as its runner built it, state and all) a :class:`RolloutEpisodeLogger`."""
    if type(logger) is not Logger:
        raise TypeError(f"expected rsl-rl's Logger, got {type(logger).__name__}")
    logger.__class__ = RolloutEpisodeLogger
    logger._pending = []
    logger._pending_logs = []
    return logger
