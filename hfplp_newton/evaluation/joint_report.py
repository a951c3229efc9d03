"""Who carries the load: per leg and gait phase, the PD tracking error and the feed-forward share of the torque.

HFPLP's premise (paper Sec. IV-A) is that stance legs hold the body through the feed-forward
torque tau_ff while the PD term tracks q_ref, so q_ref stays close to q. A policy that commands
q_ref far from the reachable pose uses the PD error as a torque command instead. This report
measures which one a checkpoint does, from a recorded walk:

- ``rms_q_err_rad``: rms(q_ref - q) over the joints of the leg and the samples of the phase;
- ``tau_ff_share``: sum |tau_ff| / (sum |tau_ff| + sum |tau_pd|), with
  tau_pd = Kp (q_ref - q) - Kd qd, the two parts of the commanded torque (Eq. 6); 0 for a
  position-only policy (DreamWaQ);
- ``mean_abs_tau_offset_Nm``: the mean |tau_offset|, the fixed zero of tau_ff
  (``env.actuator.feedforward_offset``, e.g. the stance torques): beside ``mean_abs_tau_ff_Nm`` it
  tells how much of the feed-forward torque the policy adds to that prior;
- ``phase_locked_rms_rad`` and ``residual_rms_rad``: rms(q_ref - q) split in two over the complete
  phases (a stance from touch-down to lift-off, a swing from lift-off to touch-down). The phase-locked
  part is, per joint, the mean error at the same point of the phase (``PHASE_BINS`` bins from its
  start to its end, averaged over envs and strides); the residual is the rest, with
  phase_locked^2 + residual^2 = rms^2 over those samples. A phase-locked (stride-locked) error is
  commanded stride after stride: an offset that carries a load, which tau_ff could carry instead, or a
  q_ref that runs ahead of the motion (``lead_s``); the residual is what the PD loop does not follow
  from step to step;
- ``lead_s`` and ``lead_r2``: the least-squares fit q_ref - q = lead_s * qd + c over the samples of
  the phase, and the share of the error's variance it explains: a q_ref that runs ahead of the joint's
  motion by ``lead_s`` seconds (a position command that moves the leg) rather than one offset to carry
  a load (``lead_r2`` near 0, a constant c).

Rows come per leg (``joint`` = ``all``), for all legs, and for all legs per joint type (``joint`` =
``hip``, ``thigh``, ...: a joint's name less its leg's prefix and a ``_joint`` suffix). A leg is in
stance while its foot touches the ground (contact force above 1 N).
"""

from __future__ import annotations

import numpy as np

__all__ = ["JOINT_REPORT_COLUMNS", "PHASE_BINS", "joint_report", "joint_types", "leg_of_joints", "phase_position", "stance_row"]

JOINT_REPORT_COLUMNS = ("leg", "joint", "phase", "samples", "rms_q_err_rad", "mean_abs_tau_ff_Nm", "mean_abs_tau_pd_Nm",
                        "tau_ff_share", "mean_abs_tau_offset_Nm", "phase_locked_rms_rad", "residual_rms_rad", "lead_s",
                        "lead_r2")
PHASE_BINS = 5


def leg_of_joints(joint_names: list[str], leg_names: list[str]) -> np.ndarray:
    """The index of the leg each joint belongs to: the leg whose name starts the joint's name.

    Raises:
        ValueError: If a joint matches no leg or more than one.
    """
    out = []
    for joint in joint_names:
        hits = [k for k, leg in enumerate(leg_names) if joint.startswith(leg)]
        if len(hits) != 1:
            raise ValueError(f"joint {joint!r} must start with exactly one leg name of {leg_names}, matched {len(hits)}")
        out.append(hits[0])
    return np.asarray(out)


def joint_types(joint_names: list[str], leg_names: list[str]) -> list[str]:
    """Each joint's type: its name less its leg's prefix and a ``_joint`` suffix (``FL_thigh_joint`` ->
    ``thigh``)."""
    legs = leg_of_joints(joint_names, leg_names)
    return [name[len(leg_names[k]):].removesuffix("_joint").strip("_") or name for name, k in zip(joint_names, legs, strict=True)]


def stance_row(rows: list[dict], source: str = "joint report") -> dict:
    """The all-legs, all-joints stance row of a report (a CSV of an older report without the ``joint``
    column included).

    Raises:
        ValueError: If ``rows`` has not exactly one such row.
    """
    found = [r for r in rows if r["leg"] == "all" and r.get("joint", "all") == "all" and r["phase"] == "stance"]
    if len(found) != 1:
        raise ValueError(f"{source} needs one row with leg 'all', joint 'all', phase 'stance', has {len(found)}")
    return found[0]


def phase_position(in_phase: np.ndarray, valid: np.ndarray) -> np.ndarray:
    """Where each sample lies in its phase: (k + 0.5) / n for the k-th of the n samples of a complete
    phase, NaN outside it.

    Args:
        in_phase: Per step, env and joint, whether the joint is in the phase, shape (steps, envs, joints).
        valid: Per step and env, whether the sample counts (the env has not fallen), shape (steps, envs).

    Returns:
        Shape (steps, envs, joints). A phase is complete when the samples just before and just after it
        are valid and out of the phase: a run cut by the rollout's start or end, or by a fall, is NaN.
    """
    valid = np.broadcast_to(np.asarray(valid, dtype=bool)[:, :, None], in_phase.shape)
    m = np.asarray(in_phase, dtype=bool) & valid
    steps = m.shape[0]
    t = np.arange(steps).reshape(-1, 1, 1)
    prev = np.concatenate([np.zeros_like(m[:1]), m[:-1]])
    nxt = np.concatenate([m[1:], np.zeros_like(m[:1])])
    start = np.maximum.accumulate(np.where(m & ~prev, t, -1), axis=0)
    end = np.minimum.accumulate(np.where(m & ~nxt, t, steps)[::-1], axis=0)[::-1]
    # the samples just outside a run are out of the phase by the run's definition: only their validity is checked
    before_ok = (start > 0) & np.take_along_axis(valid, np.clip(start - 1, 0, steps - 1), axis=0)
    after_ok = (end < steps - 1) & np.take_along_axis(valid, np.clip(end + 1, 0, steps - 1), axis=0)
    complete = m & before_ok & after_ok
    return np.where(complete, (t - start + 0.5) / (end - start + 1), np.nan)


def _phase_locked(err: np.ndarray, position: np.ndarray) -> np.ndarray:
    """Per sample, the mean of ``err`` over the samples of the same joint and phase bin; NaN where
    ``position`` is NaN. ``err`` and ``position``: (steps, envs, joints)."""
    joints = err.shape[-1]
    ok = ~np.isnan(position)
    b = np.minimum(np.floor(np.nan_to_num(position) * PHASE_BINS).astype(int), PHASE_BINS - 1)
    key = (np.arange(joints) * PHASE_BINS + b)[ok]
    sums = np.bincount(key, weights=err[ok], minlength=joints * PHASE_BINS)
    counts = np.bincount(key, minlength=joints * PHASE_BINS)
    out = np.full(err.shape, np.nan)
    out[ok] = (sums / np.maximum(counts, 1))[key]
    return out


def _lead(err: np.ndarray, qd: np.ndarray) -> tuple[float, float]:
    """Slope [s] and R^2 of the least-squares fit err = slope * qd + c; NaN where qd does not vary."""
    dv = qd - qd.mean()
    var_v = float(np.mean(dv**2))
    if len(err) < 2 or var_v <= 1e-12:
        return float("nan"), float("nan")
    slope = float(np.mean(dv * (err - err.mean())) / var_v)
    var_e = float(np.var(err))
    return slope, (1.0 - float(np.var(err - slope * qd)) / var_e) if var_e > 0 else float("nan")


def joint_report(
    q_ref: np.ndarray,
    q: np.ndarray,
    qd: np.ndarray,
    tau_ff: np.ndarray,
    kp: np.ndarray,
    kd: np.ndarray,
    stance: np.ndarray,
    leg_of_joint: np.ndarray,
    leg_names: list[str],
    tau_offset: np.ndarray | None = None,
    valid: np.ndarray | None = None,
    joint_type: list[str] | None = None,
) -> list[dict]:
    """Rows of the report, per leg, for all legs and for all legs per joint type, each for stance and swing.

    Args:
        q_ref, q, qd, tau_ff, kp, kd: Per step, env and joint, shape (steps, envs, joints), or
            (steps, joints) for one env [rad, rad, rad/s, N·m, N·m/rad, N·m·s/rad].
        stance: Foot contact per step, env and leg, shape (steps, envs, legs) (or (steps, legs)).
        leg_of_joint: Leg index of each joint, shape (joints,) (:func:`leg_of_joints`).
        leg_names: Names of the legs, in ``stance``'s order.
        tau_offset: The zero of tau_ff per joint, shape (joints,) [N·m]; None: 0.
        valid: Whether each step of each env counts, shape (steps, envs) (or (steps,)); None: all.
        joint_type: The type of each joint (:func:`joint_types`); None: no per-type rows.

    Returns:
        Dicts with the keys of ``JOINT_REPORT_COLUMNS``; a phase with no sample has NaN values, and the
        phase-locked split is NaN where no phase is complete.
    """
    joints = np.shape(q)[-1]
    shaped = lambda x: np.asarray(x, dtype=float).reshape(np.shape(x)[0], -1, joints)  # noqa: E731
    q_ref, q, qd, tau_ff, kp, kd = map(shaped, (q_ref, q, qd, tau_ff, kp, kd))
    steps, envs = q.shape[:2]
    valid = np.ones((steps, envs), dtype=bool) if valid is None else np.asarray(valid, dtype=bool).reshape(steps, envs)
    stance_joint = np.asarray(stance, dtype=bool).reshape(steps, envs, len(leg_names))[:, :, leg_of_joint]
    err = q_ref - q
    ff = np.abs(tau_ff)
    offset = np.broadcast_to(np.zeros(joints) if tau_offset is None else np.abs(np.asarray(tau_offset, dtype=float)), ff.shape)
    pd = np.abs(kp * err - kd * qd)
    phases = {}
    for phase, in_phase in (("stance", stance_joint), ("swing", ~stance_joint)):
        position = phase_position(in_phase, valid)
        phases[phase] = (in_phase & valid[:, :, None], ~np.isnan(position), _phase_locked(err, position))
    groups = [(name, "all", leg_of_joint == k) for k, name in enumerate(leg_names)] + [("all", "all", np.ones(joints, dtype=bool))]
    if joint_type is not None:
        types = np.asarray(joint_type)
        groups += [("all", name, types == name) for name in dict.fromkeys(joint_type)]
    rows = []
    for leg, joint, cols in groups:
        for phase, (in_phase, complete, locked) in phases.items():
            sel = in_phase & cols
            n = int(sel.sum())
            if n == 0:
                rows.append({"leg": leg, "joint": joint, "phase": phase, "samples": 0,
                             **{c: float("nan") for c in JOINT_REPORT_COLUMNS[4:]}})
                continue
            ff_sum, pd_sum = ff[sel].sum(), pd[sel].sum()
            done = complete & cols
            split = ((float(np.sqrt(np.mean(locked[done] ** 2))), float(np.sqrt(np.mean((err[done] - locked[done]) ** 2))))
                     if done.any() else (float("nan"), float("nan")))
            rows.append({
                "leg": leg, "joint": joint, "phase": phase, "samples": n,
                "rms_q_err_rad": float(np.sqrt(np.mean(err[sel] ** 2))),
                "mean_abs_tau_ff_Nm": float(ff[sel].mean()),
                "mean_abs_tau_pd_Nm": float(pd[sel].mean()),
                "tau_ff_share": float(ff_sum / (ff_sum + pd_sum)) if ff_sum + pd_sum > 0 else float("nan"),
                "mean_abs_tau_offset_Nm": float(offset[sel].mean()),
                "phase_locked_rms_rad": split[0],
                "residual_rms_rad": split[1],
                **dict(zip(("lead_s", "lead_r2"), _lead(err[sel], qd[sel]), strict=True)),
            })  # fmt: skip
    return rows
