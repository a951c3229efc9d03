"""Where the ATE under Fig. 6's steady 40 N pull comes from: per phase and axis, per policy.

The ablation scenario (``hfplp-eval --scenario ablation``, ``evaluation.experiments.ablation_ate``) pulls the base
with 40 N toward -y for 10 s while the command is v_x = 1 m/s for the first half and v_y = 1 m/s for the second, and
reports one ATE. This probe runs the same trial (the same nominal robot, trials and command) and splits it: for each
half, the mean base velocity, the mean |error| along x and along y, and the half's ATE; for a DAAC variant also the
DO's mean estimate of F_y against the applied -40 N, and the share of joint-substeps at the torque limit per joint
group. It answers whether a variant's larger ATE is a lateral drift
with the pull (v_y error in the first half), a slower walk against it (the second half), or a speed error.

The pulled trial is sensitive to the last bit: with OMP_NUM_THREADS=2 instead of 1 on the CPU, HFPLP-FT's second half
moved from 0.15 to 0.16 m/s of v_y and from 1.13 to 0.95 m/s of ATE (its first half by 0.001). Run with
OMP_NUM_THREADS=1 MKL_NUM_THREADS=1 for the numbers of docs/results.md.

Usage: python tools/experiments/pull_probe.py OUT.csv NAME=CHECKPOINT [NAME=CHECKPOINT ...]
       (NAME: a variant of hfplp-eval, e.g. HFPLP-DAAC; options --trials 5, --pull 40, --seconds 10, --pull-from 0,
       --per-second CSV, --stand, --device cpu)
"""

from __future__ import annotations

import argparse
import sys

import numpy as np
import torch

from hfplp_newton.evaluation.common import VARIANTS, Experiment, disturbance_estimate, save_csv, torque_limit_shares
from hfplp_newton.evaluation.experiments import two_phase_command
from hfplp_newton.evaluation.metrics import absolute_tracking_error
from hfplp_newton.evaluation.report import markdown_table
from hfplp_newton.evaluation.rollout import run_trial

__all__ = ["main", "phase_rows", "second_rows"]


def phase_rows(name: str, command: np.ndarray, velocity: np.ndarray, alive: np.ndarray, estimate: np.ndarray,
               pull_n: float | np.ndarray,
               limits: tuple[np.ndarray, np.ndarray, list[str], int] | None = None) -> list[dict]:
    """One row per half of the trial: mean velocity, mean |error| per axis, the ATE and (with ``limits``) the share of
    joint-substeps at the torque limit per joint group, over the steps before a fall.

    Args:
        command, velocity: (steps, envs, 3) and (steps, envs, >=2), base frame [m/s].
        alive: (steps, envs) before each env's first fall.
        estimate: (steps, envs, 3) the DO's F_ext estimate [N] (NaN for a variant without a DO).
        pull_n: the pull's magnitude [N] (applied toward -y), or one per step (steps,) for a pull that starts later.
        limits: (counts, start, joint_names, decimation) of :func:`torque_limit_shares`: the actuator's running
            ``limit_substeps`` after each step (steps, envs, joints) and before the first (envs, joints).
    """
    steps = command.shape[0]
    pull = np.broadcast_to(np.asarray(pull_n, dtype=float), (steps,))
    rows = []
    for sl in (slice(0, steps // 2), slice(steps // 2, steps)):
        phase = _phase_name(command[sl.start])
        up = alive[sl]
        if not up.any():
            rows.append({"variant": name, "phase": phase, "alive_share": 0.0})
            continue
        err = np.abs(command[sl, :, :2] - velocity[sl, :, :2])[up]
        vel = velocity[sl, :, :2][up]
        est = estimate[sl][up]
        ate = absolute_tracking_error(command[sl], velocity[sl], alive[sl])
        rows.append({
            "variant": name, "phase": phase, "alive_share": round(float(up.mean()), 3),
            "v_x_mps": round(float(vel[:, 0].mean()), 3), "v_y_mps": round(float(vel[:, 1].mean()), 3),
            "err_x_mps": round(float(err[:, 0].mean()), 3), "err_y_mps": round(float(err[:, 1].mean()), 3),
            "ate_mps": round(float(np.nanmean(ate)), 3),
            "do_f_y_n": round(float(np.mean(est[:, 1])), 1) if np.isfinite(est).all() else float("nan"),
            "applied_f_y_n": round(-float(pull[sl].mean()), 1),
        })
        if limits is not None:
            counts, start, joint_names, decimation = limits
            before = start if sl.start == 0 else counts[sl.start - 1]
            rows[-1].update(torque_limit_shares(counts[sl], before, alive[sl], joint_names, decimation))
    return rows


def _phase_name(command: np.ndarray) -> str:
    """The half's name from its command (envs, 3): "v_x = 1 m/s", "v_y = 1 m/s" or "stand"."""
    v_x, v_y = float(command[0, 0]), float(command[0, 1])
    if v_x == v_y == 0.0:
        return "stand"
    return f"v_x = {v_x:g} m/s" if abs(v_x) >= abs(v_y) else f"v_y = {v_y:g} m/s"


def second_rows(name: str, velocity: np.ndarray, alive: np.ndarray, estimate: np.ndarray, dt: float) -> list[dict]:
    """One row per whole second of the trial: the mean base v_x, v_y [m/s] and the DO's F_y estimate [N] (NaN without
    a DO) over the envs still up, e.g. how fast a policy walks sideways in each second after a pull starts."""
    per = int(round(1.0 / dt))
    rows = []
    for k in range(velocity.shape[0] // per):
        sl = slice(k * per, (k + 1) * per)
        up = alive[sl]
        if not up.any():
            break
        vel, est = velocity[sl, :, :2][up], estimate[sl][up]
        rows.append({"variant": name, "second": k, "v_x_mps": round(float(vel[:, 0].mean()), 3),
                     "v_y_mps": round(float(vel[:, 1].mean()), 3),
                     "do_f_y_n": round(float(est[:, 1].mean()), 1) if np.isfinite(est).all() else float("nan")})
    return rows


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("out", help="the CSV to write")
    p.add_argument("policies", nargs="+", metavar="NAME=CHECKPOINT")
    p.add_argument("--trials", type=int, default=5)
    p.add_argument("--pull", type=float, default=40.0, help="the pull toward -y [N]")
    p.add_argument("--seconds", type=float, default=10.0)
    p.add_argument("--pull-from", type=float, default=0.0, metavar="SECONDS",
                   help="start the pull this late (e.g. 5: with the sideways command; stage 2 trains on forces "
                        "of 1-4 s)")
    p.add_argument("--device", default="cpu")
    p.add_argument("--per-second", metavar="CSV", help="also write the mean v_x, v_y and DO F_y of each second here")
    p.add_argument("--stand", action="store_true",
                   help="a zero command instead of Fig. 6's (v_x, then v_y): the DO's reading of the pull at rest")
    args = p.parse_args(argv)
    policies = {}
    for item in args.policies:
        name, sep, path = item.partition("=")
        if not sep or name not in VARIANTS:
            print(f"pull_probe: error: {item!r} is not NAME=CHECKPOINT with NAME one of {', '.join(VARIANTS)}",
                  file=sys.stderr)
            return 2
        policies[name] = path
    if args.trials < 1 or args.seconds <= 0:
        print(f"pull_probe: error: --trials must be >= 1 and --seconds > 0, got {args.trials}, {args.seconds}",
              file=sys.stderr)
        return 2
    if not 0.0 <= args.pull_from < args.seconds:
        print(f"pull_probe: error: --pull-from must be in [0, --seconds {args.seconds}), got {args.pull_from}",
              file=sys.stderr)
        return 2
    exp = Experiment(policies, "/tmp", args.device, args.trials)
    rows, seconds = [], []
    for name in policies:
        ev = exp.load(name, args.trials)
        ev.base.sim.set_payload(torch.zeros(args.trials))
        force = torch.tensor([0.0, -args.pull, 0.0])
        pull = ev.base.sim.disturbance.pull

        def start_pull(ev, t, force=force, pull=pull):  # a step's force is set before the step
            pull[:] = force if t >= args.pull_from - 1e-9 else 0.0

        actuator = ev.base.sim.actuator
        start = actuator.limit_substeps.cpu().numpy().copy()
        command = (lambda t: (0.0, 0.0, 0.0)) if args.stand else two_phase_command(args.seconds)  # the ablation's
        tr = run_trial(ev, args.seconds, command, on_step=start_pull,
                       record={"estimate": disturbance_estimate, "pull_y": lambda e: e.base.sim.disturbance.pull[:, 1],
                               "limit_substeps": lambda e: e.base.sim.actuator.limit_substeps})
        limits = (tr.extra["limit_substeps"], start, actuator.layout.joint_names, ev.base.sim.decimation)
        pulled = -tr.extra["pull_y"][:, 0]  # the pull each step had, as start_pull set it (toward -y)
        rows += phase_rows(name, tr.command, tr.base_lin_vel, tr.alive, tr.extra["estimate"], pulled, limits)
        seconds += second_rows(name, tr.base_lin_vel, tr.alive, tr.extra["estimate"], ev.base.dt)
        print(f"[pull-probe] {name}: done", flush=True)
    save_csv(args.out, rows)
    print(markdown_table(rows), end="")
    if args.per_second:
        save_csv(args.per_second, seconds)
        print(markdown_table(seconds), end="")
    return 0


if __name__ == "__main__":
    sys.exit(main())
