"""rsl-rl log writer: TensorBoard, a ``progress.csv`` and a one-line progress report per iteration.

Plugged into rsl-rl's ``Logger`` through ``cfg["logger"] = {"class_name": ...}``.
"""

from __future__ import annotations

import atexit
import csv
import io
import os
import sys
import time
from typing import TextIO

from rsl_rl.utils.log_writer import LogWriter

from ..io import atomic_write_text

__all__ = ["EPISODE_COLUMNS", "PROGRESS_COLUMNS", "REWARD_TERM_PREFIX", "ProgressLogWriter", "read_progress"]

PROGRESS_COLUMNS = {
    "iteration": None,
    "wall_time_s": None,
    "steps_per_s": "Perf/total_fps",
    "mean_reward": "Train/mean_reward",
    "mean_episode_length": "Train/mean_episode_length",
    "terrain_level": "Curriculum/terrain_level",
    "vel_tracking_error": "Metrics/vel_tracking_error",
    "fall_rate": "Metrics/fall_rate",
    "learning_rate": "Loss/learning_rate",
    "action_std": "Policy/mean_std",
    "disturbance_scale": "Curriculum/disturbance_scale",
    "joint_tracking_scale": "Curriculum/weight_scale_joint_tracking",
    "non_finite_rate": "Episode_Termination/non_finite",
    "contact_overflows": "Metrics/contact_overflows",
    "collection_time_s": "Perf/collection_time",
    "learning_time_s": "Perf/learning_time",
    "partial_episodes": None,
}
"""Columns of ``progress.csv`` and the rsl-rl scalar each is taken from. ``partial_episodes`` is 1 on the
iterations right after a resume, whose finished episodes were cut short (see ``ProgressLogWriter``)."""

EPISODE_COLUMNS = ("mean_reward", "mean_episode_length")
"""Columns averaged over finished episodes: not comparable on rows with ``partial_episodes`` = 1."""

REWARD_TERM_PREFIX = "reward_"
"""Further columns, one per reward term: ``reward_<term>`` from the env's ``Episode_Reward/<term>``, the
term's weighted sum over the finished episodes per second of episode, before the clip at zero
(``env.rewards.only_positive``). They come after ``PROGRESS_COLUMNS`` in the order first logged and,
like ``EPISODE_COLUMNS``, are only tails on rows with ``partial_episodes`` = 1."""
_EPISODE_REWARD_TAG = "Episode_Reward/"


def read_progress(path: str) -> list[dict[str, float]]:
    """Rows of a ``progress.csv`` as floats (empty cells become NaN)."""
    with open(path, newline="") as f:
        return [{k: float(v) if v != "" else float("nan") for k, v in row.items()} for row in csv.DictReader(f)]


def _fmt_time(seconds: float) -> str:
    seconds = int(seconds)
    return f"{seconds // 3600:02d}:{seconds % 3600 // 60:02d}:{seconds % 60:02d}"


_TB_WRITERS: dict = {}
"""Open TensorBoard writers by run directory, closed at exit."""


class ProgressLogWriter(LogWriter):
    """Writes every scalar to TensorBoard and one row per iteration to ``progress.csv``.

    Args:
        log_dir: Run directory.
        total_iterations: Last iteration of the run, for the ETA.
        tensorboard: Also write TensorBoard event files.
        stream: Where the one-line report goes (default: the process's real stdout).
        partial_episodes_until: Rows of iterations before this one get ``partial_episodes`` = 1. A resumed
            run starts its episodes at random points of their length (as a fresh run does), and rsl-rl
            counts each env's reward and length from the resume on, so for one episode length the
            finished episodes it averages are only their tails: the logged mean reward and episode
            length dip to near zero, although the policy is unchanged.
    """

    def __init__(self, log_dir: str, total_iterations: int = 0, tensorboard: bool = True, stream: TextIO | None = None,
                 partial_episodes_until: int = -1):
        self.log_dir = log_dir
        self.total_iterations = total_iterations
        self.partial_episodes_until = partial_episodes_until
        self.stream = stream or sys.__stdout__
        self.path = os.path.join(log_dir, "progress.csv")
        self.rows: list[dict[str, float]] = read_progress(self.path) if os.path.isfile(self.path) else []
        self.columns = list(PROGRESS_COLUMNS) + [c for c in (self.rows[0] if self.rows else {})
                                                 if c.startswith(REWARD_TERM_PREFIX)]
        self._time_offset = self.rows[-1]["wall_time_s"] if self.rows else 0.0
        self._start = time.monotonic()
        self._first_iteration: int | None = None
        self._pending: dict[str, float] | None = None
        self._tb = None
        if tensorboard:
            try:
                from torch.utils.tensorboard import SummaryWriter
            except ImportError as err:
                raise RuntimeError(
                    "TensorBoard logging needs the 'tensorboard' package; install it or set train.tensorboard = false"
                ) from err
            if log_dir not in _TB_WRITERS:
                # one event file per run, although rsl-rl builds a log writer per learn() call (per chunk)
                _TB_WRITERS[log_dir] = SummaryWriter(log_dir=log_dir, flush_secs=10)
                atexit.register(_TB_WRITERS[log_dir].close)
            self._tb = _TB_WRITERS[log_dir]

    def add_scalar(self, tag: str, scalar_value: float, global_step: int) -> None:
        if self._tb is not None:
            self._tb.add_scalar(tag, scalar_value, global_step)
        if tag.endswith("/time"):
            return  # indexed by wall time, not iteration
        if self._pending is not None and self._pending["iteration"] != global_step:
            self._emit()
        if self._pending is None:
            self._pending = {"iteration": float(global_step),
                             "partial_episodes": float(global_step < self.partial_episodes_until)}
            if self._first_iteration is None:
                self._first_iteration = global_step
        for column, source in PROGRESS_COLUMNS.items():
            if source == tag:
                self._pending[column] = float(scalar_value)
        if tag.startswith(_EPISODE_REWARD_TAG):
            column = REWARD_TERM_PREFIX + tag[len(_EPISODE_REWARD_TAG):]
            if column not in self.columns:
                self.columns.append(column)  # the file is rewritten whole at every row, header included
            self._pending[column] = float(scalar_value)
        if tag == "Train/mean_episode_length":
            self._emit()

    def _emit(self) -> None:
        row = self._pending
        self._pending = None
        if row is None:
            return
        elapsed = time.monotonic() - self._start
        row["wall_time_s"] = self._time_offset + elapsed
        self.rows = [r for r in self.rows if r["iteration"] < row["iteration"]] + [row]
        buf = io.StringIO()
        writer = csv.DictWriter(buf, fieldnames=self.columns)
        writer.writeheader()
        for r in self.rows:
            writer.writerow({k: ("" if r.get(k) is None else r.get(k)) for k in self.columns})
        atomic_write_text(self.path, buf.getvalue())
        self.stream.write(self._line(row, elapsed) + "\n")
        self.stream.flush()

    def _line(self, row: dict[str, float], elapsed: float) -> str:
        it = int(row["iteration"])
        done = it + 1 - (self._first_iteration or 0)
        remaining = max(self.total_iterations - it - 1, 0)
        eta = elapsed / max(done, 1) * remaining
        parts = [f"it {it + 1:>5}/{self.total_iterations}"]

        def add(column: str, fmt: str) -> None:
            if column in row:
                parts.append(fmt.format(row[column]))

        add("steps_per_s", "{:>9,.0f} steps/s")
        add("mean_reward", "reward {:7.2f}")
        add("mean_episode_length", "ep len {:6.1f}")
        add("terrain_level", "terrain {:4.2f}")
        add("vel_tracking_error", "vel err {:5.3f} m/s")
        add("fall_rate", "falls {:5.1%}")
        add("disturbance_scale", "forces {:4.0%}")
        if row.get("partial_episodes"):
            parts.append("episodes cut by the resume")
        parts.append(f"{_fmt_time(row['wall_time_s'])} (ETA {_fmt_time(eta)})")
        return " | ".join(parts)

    def stop(self) -> None:
        self._emit()
        if self._tb is not None:
            self._tb.flush()
