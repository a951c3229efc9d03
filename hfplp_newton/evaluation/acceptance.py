"""The acceptance of a stage-1 policy: the issues' targets as named thresholds, judged on the check CSVs.

``tools/experiments/stage1_checks.sh RUN OUT`` writes three CSVs for a run:

- ``walk_test.csv`` (``hfplp-play --walk-test``): every kept checkpoint on flat ground at v_x = 1 m/s;
- ``joint_report.csv`` (``hfplp-play --joint-report``): the newest checkpoint's stance and swing
  rms(q_ref - q) and the share of the joint torque that comes from tau_ff;
- ``sim2sim.csv`` (``hfplp-sim2sim --scenario all --push-trials 4``): the export in CPU MuJoCo on the
  shipped Go2 MJCF, the 40 N push from both sides at four starts over a trot's two stances (one row per trial).

:func:`judge_stage1` reads them and gives, per criterion, the measured value, the target and whether
it is met. The stance criteria (rms(q_ref - q) and the tau_ff share) hold for a hybrid policy (HFPLP)
only; a position policy (DreamWaQ, no tau_ff) gets the same numbers reported beside them, not judged.
Where the walk test carries the stance columns (``hfplp-play --walk-test`` since 2026-12-18), the
verdict also lists the walk and stance criteria at every kept checkpoint and the first checkpoint that
meets them all: the time to acceptance. Given the run's reward plateau (issue 18 judges "at its plateau"),
:func:`from_plateau` sums them up over the kept checkpoints from the plateau on: how many meet them, and the walk
error's mean and spread there, so one checkpoint of a run whose speed wanders does not stand for the run.
"""

from __future__ import annotations

import math
import operator
import os
from dataclasses import asdict, dataclass

from ..io import read_csv_rows
from .common import mean_std
from .joint_report import stance_row

__all__ = ["Criterion", "from_plateau", "judge_stage1", "TARGETS"]

TARGETS = {
    # issue "HFPLP as the paper defines it", item 3 (rough curriculum, at the plateau)
    "walk_error_mps": ("<", 0.15),
    "walk_falls": ("<=", 0),
    "stance_rms_q_err_rad": ("<=", 0.08),
    "stance_tau_ff_share": (">=", 0.5),
    # issue "Sim-to-sim and deployment", item 3 (the shipped Menagerie MJCF)
    "sim2sim_walk_error_mps": ("<=", 0.15),
    "sim2sim_walk_fell": ("<=", 0),
    "sim2sim_push_falls": ("<=", 0),  # over the 40 N push trials (both sides, several starts: --push-trials)
}
"""Criterion -> (comparison, threshold)."""

_HYBRID_ONLY = ("stance_rms_q_err_rad", "stance_tau_ff_share")
_PER_CHECKPOINT = {"walk_error_mps": "vel_tracking_error_mps", "walk_falls": "falls",
                   "stance_rms_q_err_rad": "stance_rms_q_err_rad", "stance_tau_ff_share": "stance_tau_ff_share"}
"""The criteria the walk test measures at every kept checkpoint -> its column."""
_COMPARE = {"<": operator.lt, "<=": operator.le, ">=": operator.ge}


@dataclass(frozen=True)
class Criterion:
    name: str
    value: float
    op: str
    target: float
    judged: bool
    """False where the criterion does not apply (the stance terms of a position policy)."""

    @property
    def met(self) -> bool:
        return not math.isnan(self.value) and _COMPARE[self.op](self.value, self.target)


def _rows(path: str) -> list[dict[str, str]]:
    return read_csv_rows(path, hint="run tools/experiments/stage1_checks.sh first")


def _one(rows: list[dict[str, str]], path: str, **match: str) -> dict[str, str]:
    found = [r for r in rows if all(r.get(k) == v for k, v in match.items())]
    if len(found) != 1:
        raise ValueError(f"acceptance: {path} needs one row with {match}, has {len(found)}")
    return found[0]


def _judged(name: str, hybrid: bool) -> bool:
    """Whether criterion ``name`` applies: the stance criteria to a hybrid policy only."""
    return hybrid or name not in _HYBRID_ONLY


def _met(name: str, value: float) -> bool:
    return Criterion(name, value, *TARGETS[name], judged=True).met


def _per_checkpoint(walk: list[dict[str, str]], hybrid: bool) -> list[dict]:
    """Per walk-tested checkpoint: its iteration, training time, the walk-test criteria's values and whether
    all the judged ones are met (None where the table lacks the stance columns)."""
    out = []
    for r in walk:
        values = {n: float(r.get(col) or "nan") for n, col in _PER_CHECKPOINT.items()}
        judged = [n for n in values if _judged(n, hybrid)]
        known = all(not math.isnan(values[n]) for n in judged)
        out.append({"iteration": int(float(r["iteration"])), "wall_time_s": float(r["wall_time_s"]), **values,
                    "met": all(_met(n, values[n]) for n in judged) if known else None})
    return out


def from_plateau(checkpoints: list[dict], plateau_iteration: int | None, reason: str = "") -> dict:
    """The walk-test criteria over the kept ``checkpoints`` (:func:`_per_checkpoint`) at and after
    ``plateau_iteration``: ``{"plateau_iteration", "kept", "meeting": how many meet every judged criterion,
    "walk_error_mean_mps", "walk_error_std_mps"}`` (population std; NaN where none is kept there).
    ``plateau_iteration`` None (the run has none; ``reason`` says why) gives ``{"plateau_iteration": None,
    "reason": reason}``."""
    if plateau_iteration is None:
        return {"plateau_iteration": None, "reason": reason}
    late = [c for c in checkpoints if c["iteration"] >= plateau_iteration]
    mean, std = mean_std([c["walk_error_mps"] for c in late])
    return {"plateau_iteration": plateau_iteration, "kept": len(late), "meeting": sum(bool(c["met"]) for c in late),
            "walk_error_mean_mps": mean, "walk_error_std_mps": std}


def judge_stage1(checks_dir: str) -> dict:
    """Judge a run's check CSVs in ``checks_dir`` against :data:`TARGETS`.

    Returns:
        ``{"hybrid": bool, "iteration": newest walk-tested iteration, "first_walking_iteration" and
        "first_walking_wall_time_s": the first kept checkpoint whose walk test passed and its training
        time (None if none), "criteria": [Criterion as dict + "met"], "accepted": every judged
        criterion met, "checkpoints": the walk-test criteria at every kept checkpoint
        (:func:`_per_checkpoint`), "first_accepted_iteration" and "first_accepted_wall_time_s": the first
        checkpoint meeting them all (None if none)}``.

    Raises:
        FileNotFoundError: If a CSV is missing.
        ValueError: If a CSV lacks the rows it needs.
    """
    walk_path, joint_path, s2s_path = (os.path.join(checks_dir, n) for n in
                                       ("walk_test.csv", "joint_report.csv", "sim2sim.csv"))
    walk = sorted(_rows(walk_path), key=lambda r: float(r["iteration"]))
    stance = stance_row(_rows(joint_path), f"acceptance: {joint_path}")
    s2s = _rows(s2s_path)
    s2s_walk = _one(s2s, s2s_path, scenario="walk")
    s2s_pushes = [r for r in s2s if r.get("scenario") == "push"]
    if not s2s_pushes:
        raise ValueError(f"acceptance: {s2s_path} needs at least one row with {{'scenario': 'push'}}, has none")
    tau_ff = float(stance["mean_abs_tau_ff_Nm"])
    hybrid = not math.isnan(tau_ff) and tau_ff > 0.0
    values = {
        "walk_error_mps": float(walk[-1]["vel_tracking_error_mps"]),
        "walk_falls": float(walk[-1]["falls"]),
        "stance_rms_q_err_rad": float(stance["rms_q_err_rad"]),
        "stance_tau_ff_share": float(stance["tau_ff_share"]),
        "sim2sim_walk_error_mps": float(s2s_walk["vel_tracking_error_mps"]),
        "sim2sim_walk_fell": float(s2s_walk["fell"]),
        "sim2sim_push_falls": float(sum(int(r["fell"]) for r in s2s_pushes)),
    }
    criteria = [Criterion(n, values[n], op, t, _judged(n, hybrid)) for n, (op, t) in TARGETS.items()]
    first = next((r for r in walk if int(r["walks"])), None)  # hfplp-play writes 0 / 1
    checkpoints = _per_checkpoint(walk, hybrid)
    accepted_at = next((c for c in checkpoints if c["met"]), None)
    return {
        "hybrid": hybrid,
        "iteration": int(float(walk[-1]["iteration"])),
        "first_walking_iteration": None if first is None else int(float(first["iteration"])),
        "first_walking_wall_time_s": None if first is None else float(first["wall_time_s"]),
        "criteria": [asdict(c) | {"met": c.met} for c in criteria],
        "accepted": all(c.met for c in criteria if c.judged),
        "checkpoints": checkpoints,
        "first_accepted_iteration": None if accepted_at is None else accepted_at["iteration"],
        "first_accepted_wall_time_s": None if accepted_at is None else accepted_at["wall_time_s"],
    }
