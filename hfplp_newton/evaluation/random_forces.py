"""Robustness to the training's random forces: success rate and ATE while walking under them.

Stage 2 (the -FT and DAAC variants) is trained "in environments with random disturbances" (paper
Sec. IV-C): forces on the base COM, uniform in [-100, 100] N along x and y and [-200, 0] N along z,
held 1-4 s each. The paper has no figure for this; it is the measure of what stage 2 is trained for,
read in the training simulator (a sim2sim push only adds the second simulator's differences). Every
trial is disturbed (``disturbed_fraction`` 1), on a plane without domain randomization, walking at
``SPEED``; the force range is scaled by each of ``FORCE_SCALES`` (1 = the training range).
``force_mean_n`` is the mean |F| over the trials' steps before a fall, the calm periods included
(each episode starts with one of up to 4 s).
"""

from __future__ import annotations

import numpy as np

from .common import Experiment, block_stats, pyplot, save_csv, save_figure, torque_limit_shares
from .metrics import absolute_tracking_error
from .rollout import run_trial

__all__ = ["FORCE_SCALES", "SPEED", "TRIALS_PER_UNIT", "random_forces"]

FORCE_SCALES = (0.0, 0.5, 1.0, 1.5)
"""Multiples of the paper's random force range: 0 is the policy's own falls at ``SPEED`` (the reference),
1.5 probes the margin beyond training."""
SPEED = 0.5
"""Forward command [m/s] (the speed of issue 21's lateral push)."""
TRIALS_PER_UNIT = 8
"""Parallel envs per ``--trials`` unit and force scale: 40 at the default 5 trials."""

PAPER_FORCES = [
    "env.disturbance.enabled=true",
    "env.disturbance.disturbed_fraction=1.0",
    "env.disturbance.force_min=[-100.0, -100.0, -200.0]",
    "env.disturbance.force_max=[100.0, 100.0, 0.0]",
    "env.disturbance.duration_s=[1.0, 4.0]",
    "env.disturbance.impulse_interval_s=0.0",
    "env.disturbance.curriculum_steps=0",
]
"""Paper Sec. IV-C's force distribution, pinned so that every variant meets the same forces."""


def random_forces(exp: Experiment) -> dict:
    """SR, falls and ATE of every variant at ``SPEED`` for 10 s under the random forces at each scale."""
    plt = pyplot()
    n = exp.trials * TRIALS_PER_UNIT
    seconds = exp.seconds(10.0)
    table = []
    fig, (ax_sr, ax_ate) = plt.subplots(1, 2, figsize=(10, 4))
    for name in exp.available():
        ev = exp.load(name, n, extra=PAPER_FORCES)
        sim = ev.base.sim
        names = sim.actuator.layout.joint_names
        block = []
        for scale in FORCE_SCALES:
            sim.disturbance.force_scale.fill_(scale)
            start = sim.actuator.limit_substeps.cpu().numpy().copy()
            tr = run_trial(ev, seconds, lambda t: (SPEED, 0.0, 0.0),
                           record={"limit_substeps": lambda e: e.base.sim.actuator.limit_substeps,
                                   "force": lambda e: e.base.sim.disturbance.force_ext})
            ate = absolute_tracking_error(tr.command, tr.base_lin_vel, tr.alive)
            force = np.linalg.norm(tr.extra["force"], axis=-1)[tr.alive]
            block.append({"variant": name, "force_scale": scale, "trials": n, "falls": int(tr.fell.sum()),
                          **block_stats(ate, tr.fell, 0, n),
                          "force_mean_n": round(float(force.mean()), 1) if force.size else float("nan"),
                          **torque_limit_shares(tr.extra["limit_substeps"], start, tr.alive, names, sim.decimation)})
        table += block
        ax_sr.plot(FORCE_SCALES, [r["success_rate"] for r in block], "o-", label=name)
        ax_ate.plot(FORCE_SCALES, [r["ate_mean_mps"] for r in block], "o-", label=name)
    for ax, label in ((ax_sr, "success rate"), (ax_ate, "ATE [m/s]")):
        ax.set_xlabel("random force range [x training range]")
        ax.set_ylabel(label)
    ax_sr.legend(fontsize=7)
    fig.suptitle(f"Walking at {SPEED} m/s under the training's random forces, {n} trials x {seconds:g} s")
    return {"title": "Random forces of training: success rate and ATE", "table": table,
            "figures": [save_figure(fig, exp.path("random_forces.png"))],
            "csv": [save_csv(exp.path("random_forces.csv"), table)]}
