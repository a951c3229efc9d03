"""Shared pieces of the experiments: variants, files, plots, and quantities read off a rollout."""

from __future__ import annotations

import csv
import io
import os
from dataclasses import dataclass

import numpy as np
import torch

from ..io import atomic_write_text
from .rollout import EvalPolicy, load_eval_policy, nominal_overrides

__all__ = [
    "JOINT_GROUPS",
    "torque_limit_shares",
    "VARIANTS",
    "Experiment",
    "block_stats",
    "disturbance_estimate",
    "foot_forces",
    "pyplot",
    "save_csv",
    "save_figure",
]

VARIANTS = ("DreamWaQ", "HFPLP", "DreamWaQ-FT", "DreamWaQ-DAAC", "HFPLP-FT", "HFPLP-DAAC w/o DO", "HFPLP-DAAC")
"""The two stage-1 policies, then the paper's five (Sec. V) in its order."""


@dataclass
class Experiment:
    """Where an experiment reads its policies and writes its files."""

    policies: dict[str, str]
    """Variant name -> checkpoint (file or run directory)."""
    out_dir: str
    device: str = "cpu"
    trials: int = 5
    seed: int = 0
    time_scale: float = 1.0
    """Multiplies every trial duration (below 1 for quick smoke runs)."""

    def available(self, names=VARIANTS) -> list[str]:
        return [n for n in names if n in self.policies]

    def load(self, name: str, num_envs: int, terrain: str = "plane", extra: list[str] | None = None) -> EvalPolicy:
        overrides = nominal_overrides(num_envs, self.seed, terrain) + [
            "env.robot.init_yaw=[0.0, 0.0]",
            "env.robot.init_joint_pos_scale=[1.0, 1.0]",
            "env.robot.init_base_vel=0.0",
            "env.robot.init_xy_offset=0.0",
            *(extra or []),
        ]
        return load_eval_policy(name, self.policies[name], self.device, overrides)

    def seconds(self, s: float) -> float:
        return max(s * self.time_scale, 0.1)

    def path(self, name: str) -> str:
        os.makedirs(self.out_dir, exist_ok=True)
        return os.path.join(self.out_dir, name)


def save_csv(path: str, rows: list[dict]) -> str:
    """Write ``rows`` (dicts) atomically, one column per key in the order keys first appear, a row without a key
    leaving its cell empty (a table extended by rows that carry a newer column); returns the path."""
    buf = io.StringIO()
    if rows:
        writer = csv.DictWriter(buf, fieldnames=list(dict.fromkeys(k for r in rows for k in r)), restval="")
        writer.writeheader()
        writer.writerows(rows)
    atomic_write_text(path, buf.getvalue())
    return path


def pyplot():
    """matplotlib's pyplot on the file-only Agg backend (evaluations run headless)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def save_figure(fig, path: str) -> str:
    """Save a matplotlib figure as PNG through a temporary file; returns the path."""
    import matplotlib.pyplot as plt

    from ..io import atomic_open

    with atomic_open(path, "wb") as f:
        fig.savefig(f, format="png", dpi=120, bbox_inches="tight")
    plt.close(fig)
    return path


def disturbance_estimate(ev: EvalPolicy) -> torch.Tensor:
    """The DO's F_ext estimate [N] (base frame) of a DAAC variant, or NaN for variants without a DO."""
    actor = ev.policy
    observer = getattr(actor, "observer", None)
    n = ev.env.num_envs
    if observer is None:
        return torch.full((n, 3), float("nan"), device=ev.base.device)
    with torch.no_grad():
        return observer.external_force(ev.env.get_observations()["policy"])


def foot_forces(ev: EvalPolicy, torques: torch.Tensor) -> torch.Tensor:
    """Foot forces F = J^-T tau of each leg, base frame [N], shape (envs, legs, 3).

    ``torques`` (envs, 12) are joint torques in the model's order; each leg's 3x3 Jacobian maps its
    joint rates to its foot's velocity relative to the base.
    """
    import newton
    import warp as wp

    from ..math import quat_rotate_inv

    base = ev.base
    sim, lay = base.sim, base.sim.layout
    model = sim.model
    J = newton.eval_jacobian(model, sim.state)
    J = wp.to_torch(J)  # (envs, links*6, dofs)
    feet = torch.as_tensor(lay.foot_bodies, device=J.device)
    com_w = sim.body_q[:, lay.foot_bodies, :3] + _rotate(sim.body_q[:, lay.foot_bodies, 3:7], base._foot_com)
    r = base.foot_pos - com_w  # lever from the calf COM to the foot [m]
    out = torch.zeros(base.num_envs, len(feet), 3, device=J.device)
    for leg, link in enumerate(lay.foot_bodies):
        cols = slice(lay.dof_offset + 3 * leg, lay.dof_offset + 3 * leg + 3)
        jv = J[:, 6 * link : 6 * link + 3, cols]
        jw = J[:, 6 * link + 3 : 6 * link + 6, cols]
        j_foot = jv - torch.cross(r[:, leg].unsqueeze(-1).expand_as(jw), jw, dim=1)
        j_base = torch.stack([quat_rotate_inv(base.base_quat, j_foot[:, :, c]) for c in range(3)], dim=-1)
        tau = torques[:, 3 * leg : 3 * leg + 3]
        out[:, leg] = torch.linalg.solve(j_base.transpose(1, 2), tau.unsqueeze(-1)).squeeze(-1)
    return out


def _rotate(q: torch.Tensor, v: torch.Tensor) -> torch.Tensor:
    from ..math import quat_rotate

    return quat_rotate(q, v.expand(q.shape[:-1] + (3,)))


def block_stats(ate: np.ndarray, fell: np.ndarray, index: int, trials: int) -> dict[str, float]:
    """Success rate and ATE mean/std of the ``index``-th block of ``trials`` envs (one sweep condition).

    The ATE is over the trials that did not fall (NaN when all fell, the paper's "-"): a fallen
    trial's error before its fall measures a different, shorter walk.
    """
    from .metrics import success_rate

    sl = slice(index * trials, (index + 1) * trials)
    m, s = mean_std(np.asarray(ate)[sl][~np.asarray(fell, dtype=bool)[sl]])
    return {"success_rate": success_rate(fell[sl]), "ate_mean_mps": round(m, 3), "ate_std_mps": round(s, 3)}


JOINT_GROUPS = ("hip", "thigh", "calf")


def torque_limit_shares(counts: np.ndarray, start: np.ndarray, alive: np.ndarray, joint_names: list[str],
                        decimation: int, envs: slice = slice(None)) -> dict[str, float]:
    """Share of joint-substeps whose torque sat at the motor limit, per joint group, before any fall.

    Args:
        counts: The actuator's running ``limit_substeps`` after each policy step, (steps, envs, joints).
        start: The same counter before the first step, (envs, joints).
        alive: (steps, envs) before the first fall (:class:`~hfplp_newton.evaluation.rollout.Trace`).
        joint_names: Joint names in the actuator's order (``FL_hip_joint`` ...).
        decimation: Physics substeps per policy step.
        envs: The envs of one condition.

    Returns:
        ``{"at_limit_hip": ..., "at_limit_thigh": ..., "at_limit_calf": ...}``, each in [0, 1]
        (NaN where no step was alive).
    """
    per_step = np.diff(np.concatenate([np.asarray(start)[None], np.asarray(counts)]), axis=0)[:, envs]
    keep = np.asarray(alive, dtype=bool)[:, envs]
    out = {}
    for group in JOINT_GROUPS:
        cols = [i for i, name in enumerate(joint_names) if f"_{group}" in name]
        if not cols:
            raise ValueError(f"no joint of group {group!r} in {joint_names}")
        total = keep.sum() * len(cols) * decimation
        hits = (per_step[..., cols] * keep[..., None]).sum()
        out[f"at_limit_{group}"] = round(float(hits / total), 4) if total else float("nan")
    return out


def mean_std(values: np.ndarray) -> tuple[float, float]:
    v = np.asarray(values, dtype=float)
    v = v[np.isfinite(v)]
    return (float(v.mean()), float(v.std())) if v.size else (float("nan"), float("nan"))
