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
  tells how much of the feed-forward torque the policy adds to that prior.

A leg is in stance while its foot touches the ground (contact force above 1 N).
"""

from __future__ import annotations

import numpy as np

__all__ = ["JOINT_REPORT_COLUMNS", "joint_report", "leg_of_joints"]

JOINT_REPORT_COLUMNS = ("leg", "phase", "samples", "rms_q_err_rad", "mean_abs_tau_ff_Nm", "mean_abs_tau_pd_Nm", "tau_ff_share",
                        "mean_abs_tau_offset_Nm")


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
) -> list[dict]:
    """Rows of the report, per leg and for all legs, each for stance and swing.

    Args:
        q_ref, q, qd, tau_ff, kp, kd: Per sample (any leading shape) and joint, shape (..., joints)
            [rad, rad, rad/s, N·m, N·m/rad, N·m·s/rad].
        stance: Foot contact per sample and leg, shape (..., legs).
        leg_of_joint: Leg index of each joint, shape (joints,) (:func:`leg_of_joints`).
        leg_names: Names of the legs, in ``stance``'s order.
        tau_offset: The zero of tau_ff per joint, shape (joints,) [N·m]; None: 0.

    Returns:
        Dicts with the keys of ``JOINT_REPORT_COLUMNS``; a phase with no sample has NaN values.
    """
    joints = q.shape[-1]
    flat = lambda x: np.asarray(x, dtype=float).reshape(-1, joints)  # noqa: E731
    q_ref, q, qd, tau_ff, kp, kd = map(flat, (q_ref, q, qd, tau_ff, kp, kd))
    stance_joint = np.asarray(stance, dtype=bool).reshape(-1, len(leg_names))[:, leg_of_joint]  # (samples, joints)
    err = q_ref - q
    ff = np.abs(tau_ff)
    offset = np.broadcast_to(np.zeros(joints) if tau_offset is None else np.abs(np.asarray(tau_offset, dtype=float)), ff.shape)
    pd = np.abs(kp * err - kd * qd)
    rows = []
    groups = [(name, leg_of_joint == k) for k, name in enumerate(leg_names)] + [("all", np.ones(joints, dtype=bool))]
    for leg, cols in groups:
        for phase, in_phase in (("stance", stance_joint), ("swing", ~stance_joint)):
            sel = in_phase & cols[None, :]
            n = int(sel.sum())
            if n == 0:
                rows.append({"leg": leg, "phase": phase, "samples": 0, **{c: float("nan") for c in JOINT_REPORT_COLUMNS[3:]}})
                continue
            ff_sum, pd_sum = ff[sel].sum(), pd[sel].sum()
            rows.append({
                "leg": leg, "phase": phase, "samples": n,
                "rms_q_err_rad": float(np.sqrt(np.mean(err[sel] ** 2))),
                "mean_abs_tau_ff_Nm": float(ff[sel].mean()),
                "mean_abs_tau_pd_Nm": float(pd[sel].mean()),
                "tau_ff_share": float(ff_sum / (ff_sum + pd_sum)) if ff_sum + pd_sum > 0 else float("nan"),
                "mean_abs_tau_offset_Nm": float(offset[sel].mean()),
            })  # fmt: skip
    return rows
