"""Metrics of the paper's experiments, defined on recorded trajectories (numpy arrays, SI units).

- Fall: the env's termination rule (``env.terminations``): a termination shape (the base) touching
  the terrain, the base tilted past ``max_tilt``, or the base lower than ``min_base_height`` above
  the terrain for ``min_base_height_s``. Contact with a prop, a payload or the pendulum is not a fall.
- ATE (absolute tracking error): mean over the trial of |v_cmd - v|, the norm of the planar
  velocity error [m/s], over the steps before any fall; a condition's ATE is the mean over its
  trials that did not fall (NaN, the paper's "-", when all fell).
- SR (success rate): share of trials without a fall.
- LD (lateral displacement): largest distance of the base from the commanded straight path [m].
- Hit rate (impact): share of trials in which the pendulum's bob lost over a third of its swing
  energy in its first swing, i.e. struck the robot (a robot off the path is not struck). The
  impact table's weight-0 rows keep the bob held (no strike): their LD is the policy's own drift,
  and ``ld_minus_drift_m`` is the LD under impact less that drift.
  Struck SR: SR over the struck trials only.
- Traversal rate (terrain): share of trials that did not fall and covered at least half of the
  commanded distance.
- Conditions: a nominal robot (no domain randomization, no random forces, a fixed seed), with the
  training's observation noise kept as sensor noise.
"""

from __future__ import annotations

import numpy as np

__all__ = ["absolute_tracking_error", "lateral_displacement", "rmse", "success_rate"]


def absolute_tracking_error(v_cmd: np.ndarray, v: np.ndarray, alive: np.ndarray | None = None) -> np.ndarray:
    """ATE per trial: mean_t |v_cmd(t) - v(t)| over the planar components.

    Args:
        v_cmd: Commanded velocity, shape (steps, trials, 2) or (steps, trials, 3) (yaw rate ignored).
        v: Measured base velocity in the same frame and shape.
        alive: Optional (steps, trials) mask; steps after a fall are excluded.

    Returns:
        ATE of each trial [m/s], shape (trials,); NaN for a trial with no valid step.
    """
    err = np.linalg.norm(np.asarray(v_cmd)[..., :2] - np.asarray(v)[..., :2], axis=-1)
    mask = np.ones_like(err, dtype=bool) if alive is None else np.asarray(alive, dtype=bool)
    counts = mask.sum(axis=0)
    with np.errstate(invalid="ignore", divide="ignore"):
        return np.where(counts > 0, (err * mask).sum(axis=0) / np.maximum(counts, 1), np.nan)


def success_rate(fell: np.ndarray) -> float:
    """Share of trials that did not fall, in [0, 1]."""
    fell = np.asarray(fell, dtype=bool)
    if fell.size == 0:
        raise ValueError("success_rate needs at least one trial")
    return float((~fell).mean())  # the count of survivors over trials: 0.8, not 1 - 0.2 = 0.7999...


def lateral_displacement(positions: np.ndarray, start: np.ndarray, direction: np.ndarray) -> np.ndarray:
    """LD per trial: max_t of the distance of the base from the line through ``start`` along ``direction``.

    Args:
        positions: Base xy positions, shape (steps, trials, 2) [m].
        start: Path start per trial, shape (trials, 2) [m].
        direction: Commanded heading per trial, shape (trials, 2) (normalized here).
    """
    d = np.asarray(direction, dtype=float)
    d = d / np.linalg.norm(d, axis=-1, keepdims=True)
    rel = np.asarray(positions, dtype=float) - np.asarray(start, dtype=float)[None]
    lateral = rel[..., 0] * d[None, :, 1] - rel[..., 1] * d[None, :, 0]
    return np.abs(lateral).max(axis=0)


def rmse(estimate: np.ndarray, truth: np.ndarray, axis=None) -> np.ndarray:
    """Root mean square error."""
    return np.sqrt(np.mean(np.square(np.asarray(estimate) - np.asarray(truth)), axis=axis))
