"""The paper's simulation and (here simulated) real-robot experiments, one function each.

Each function takes an :class:`~hfplp_newton.evaluation.common.Experiment`, writes its CSV and PNG
files into ``exp.out_dir`` and returns a summary dict (``title``, ``table`` rows, ``figures``) for
the report. Trials of one condition run as parallel envs of one simulation; per-env actuator gains
and payloads make a sweep one rollout.
"""

from __future__ import annotations

import numpy as np
import torch

from ..gm_observer import GeneralizedMomentumObserver
from ..math import quat_rotate_inv
from .common import (Experiment, block_stats, disturbance_estimate, foot_forces, pyplot, save_csv, save_figure,
                     torque_limit_shares)
from .metrics import absolute_tracking_error, rmse
from .rollout import run_trial

__all__ = ["actuator_mismatch", "ablation_ate", "disturbance_adaptation", "joint_tracking", "payload", "two_phase_command"]

FR_LEG = slice(3, 6)  # FR hip, thigh, calf in the Go2's joint order


def joint_tracking(exp: Experiment) -> dict:
    """Fig. 1: front-right leg q_ref vs q at v_x = 1 m/s, DreamWaQ-FT vs HFPLP-DAAC."""
    plt = pyplot()
    names = exp.available(("DreamWaQ-FT", "HFPLP-DAAC"))
    rows, table = [], []
    fig, axes = plt.subplots(3, 1, figsize=(8, 7), sharex=True)
    for name in names:
        ev = exp.load(name, 1)
        act = ev.base.sim.actuator
        tr = run_trial(ev, exp.seconds(6.0), lambda t: (1.0, 0.0, 0.0),
                       record={"q_ref": lambda e: e.base.sim.actuator.q_ref[:, FR_LEG],
                               "q": lambda e: e.base.joint_pos[:, FR_LEG]})
        q_ref, q = tr.extra["q_ref"][:, 0], tr.extra["q"][:, 0]
        keep = (tr.time >= tr.time[-1] - 2.0) & tr.alive[:, 0]  # the last 2 s, before any fall
        for j, joint in enumerate(act.layout.joint_names[FR_LEG]):
            err = rmse(q_ref[keep, j], q[keep, j]) if keep.any() else float("nan")
            table.append({"variant": name, "joint": joint, "rmse_rad": round(float(err), 4), "fell": bool(tr.fell[0])})
            axes[j].plot(tr.time[keep], q[keep, j], label=f"{name} q")
            axes[j].plot(tr.time[keep], q_ref[keep, j], "--", label=f"{name} q_ref")
            axes[j].set_ylabel(f"{joint} [rad]")
        rows += [{"variant": name, "time_s": float(t), **{f"q_ref_{k}": float(q_ref[i, k]) for k in range(3)},
                  **{f"q_{k}": float(q[i, k]) for k in range(3)}} for i, t in enumerate(tr.time)]
    axes[0].legend(fontsize=7)
    axes[-1].set_xlabel("time [s]")
    fig.suptitle("FR leg joint tracking at v_x = 1 m/s")
    return {
        "title": "Joint tracking of the front-right leg (Fig. 1)",
        "table": table,
        "figures": [save_figure(fig, exp.path("joint_tracking.png"))],
        "csv": [save_csv(exp.path("joint_tracking.csv"), rows)],
    }


def gm_external_force(gm: GeneralizedMomentumObserver, ev) -> torch.Tensor:
    """F_ext from the classical GM observer, base frame [N].

    The observer's first three components are the world-frame sum of all external forces on the
    floating base; the contact forces (from the simulator's sensors, as a real robot would get from
    foot force sensing) are subtracted. It is sampled at the policy rate with the last substep's
    torques, so it lags the force a little more than its cutoff alone implies.
    """
    base = ev.base
    sim = base.sim
    joint_f = torch.zeros(base.num_envs, gm.dofs, device=base.device)
    lay = sim.layout
    joint_f[:, lay.joint_dofs] = sim.actuator.tau_applied
    gm.reset(base.episode_steps == 0)  # a reset teleports the robot: restart the filter
    tau_d = gm.update(sim.state, joint_f)
    force_w = tau_d[:, :3] - sim.contact_force.sum(dim=1)
    return quat_rotate_inv(base.base_quat, force_w)


def _switching_force(t: float, magnitude: float = 100.0, period: float = 5.0) -> tuple[float, float]:
    """+X, +Y, -X, -Y, each for ``period`` seconds."""
    phase = int(t // period) % 4
    return [(magnitude, 0.0), (0.0, magnitude), (-magnitude, 0.0), (0.0, -magnitude)][phase]


def disturbance_adaptation(exp: Experiment) -> dict:
    """Figs. 2-3: 100 N along X and Y, switching every 5 s: applied force, DO estimate, DAAC foot force, tracking."""
    plt = pyplot()
    names = exp.available(("HFPLP-DAAC", "DreamWaQ-DAAC"))
    table, rows, figures = [], [], []
    for name in names:
        ev = exp.load(name, 1)

        def push(e, t):
            fx, fy = _switching_force(t)
            e.base.sim.disturbance.pull[:] = torch.tensor([fx, fy, 0.0])

        gm = GeneralizedMomentumObserver(ev.base.sim.model, ev.base.dt, cutoff=20.0)
        record = {
            "applied": lambda e: e.base.external_force_base,
            "estimate": disturbance_estimate,
            "gm": lambda e: gm_external_force(gm, e),
            "foot_force": lambda e: foot_forces(e, e.base.sim.actuator.delta_tau).sum(dim=1),
        }
        tr = run_trial(ev, exp.seconds(20.0), lambda t: (1.0, 0.0, 0.0), on_step=push, record=record)
        applied, estimate, gm_est, foot = (tr.extra[k][:, 0] for k in ("applied", "estimate", "gm", "foot_force"))
        up = tr.alive[:, 0]  # before any fall: a fallen robot's estimate says nothing about walking under a push
        err = rmse(estimate[up, :2], applied[up, :2], axis=0)
        gm_err = rmse(gm_est[up, :2], applied[up, :2], axis=0)
        table.append({"variant": name, "do_rmse_x_N": round(float(err[0]), 2), "do_rmse_y_N": round(float(err[1]), 2),
                      "gm_rmse_x_N": round(float(gm_err[0]), 2), "gm_rmse_y_N": round(float(gm_err[1]), 2),
                      "ate_mps": round(float(absolute_tracking_error(tr.command, tr.base_lin_vel, tr.alive)[0]), 3),
                      "fell": bool(tr.fell[0]), "seconds_before_fall": round(float(up.sum() * ev.base.dt), 2)})
        fig, axes = plt.subplots(3, 1, figsize=(8, 8), sharex=True)
        for k, axis in enumerate("XY"):
            axes[k].plot(tr.time, applied[:, k], label="applied F_ext")
            axes[k].plot(tr.time, estimate[:, k], label="DO estimate")
            axes[k].plot(tr.time, gm_est[:, k], ":", label="GM observer (model-based reference)")
            axes[k].plot(tr.time, foot[:, k], label="DAAC foot force (sum, J^-T dtau)")
            axes[k].set_ylabel(f"F_{axis} [N]")
        axes[2].plot(tr.time, tr.command[:, 0, 0], "k--", label="v_x command")
        axes[2].plot(tr.time, tr.base_lin_vel[:, 0, 0], label="v_x")
        axes[2].plot(tr.time, tr.base_lin_vel[:, 0, 1], label="v_y")
        axes[2].set_ylabel("velocity [m/s]")
        axes[2].set_xlabel("time [s]")
        for ax in axes:
            ax.legend(fontsize=7)
        fig.suptitle(f"{name}: switching 100 N disturbance")
        slug = name.lower().replace(" ", "_").replace("/", "")
        figures.append(save_figure(fig, exp.path(f"disturbance_adaptation_{slug}.png")))
        rows += [{"variant": name, "time_s": float(t), "applied_x": float(applied[i, 0]), "applied_y": float(applied[i, 1]),
                  "estimate_x": float(estimate[i, 0]), "estimate_y": float(estimate[i, 1]), "foot_x": float(foot[i, 0]),
                  "foot_y": float(foot[i, 1]), "v_x": float(tr.base_lin_vel[i, 0, 0]), "v_y": float(tr.base_lin_vel[i, 0, 1])}
                 for i, t in enumerate(tr.time)]
    return {"title": "Disturbance adaptation (Figs. 2-3)", "table": table, "figures": figures,
            "csv": [save_csv(exp.path("disturbance_adaptation.csv"), rows)]}


def two_phase_command(seconds: float):
    """v_x = 1 m/s for the first half, then v_y = 1 m/s (the ablation protocol)."""
    return lambda t: (1.0, 0.0, 0.0) if t < seconds / 2 else (0.0, 1.0, 0.0)


def ablation_ate(exp: Experiment) -> dict:
    """Fig. 6: ATE of all variants under nominal, 5 kg payload and a 40 N lateral pull."""
    plt = pyplot()
    conditions = {"nominal": (0.0, 0.0), "payload 5 kg": (5.0, 0.0), "pull 40 N": (0.0, 40.0)}
    seconds = exp.seconds(10.0)
    table = []
    for name in exp.available():
        ev = exp.load(name, exp.trials)
        for cond, (payload, pull) in conditions.items():
            ev.base.sim.set_payload(torch.full((exp.trials,), payload))
            ev.base.sim.disturbance.pull[:] = torch.tensor([0.0, -pull, 0.0])
            tr = run_trial(ev, seconds, two_phase_command(seconds))
            ate = absolute_tracking_error(tr.command, tr.base_lin_vel, tr.alive)
            table.append({"variant": name, "condition": cond, **block_stats(ate, tr.fell, 0, exp.trials)})
        ev.base.sim.set_payload(torch.zeros(exp.trials))
    fig, ax = plt.subplots(figsize=(8, 4))
    names = exp.available()
    width = 0.8 / max(len(names), 1)
    for i, name in enumerate(names):
        vals = [r for r in table if r["variant"] == name]
        ax.bar(np.arange(len(conditions)) + i * width, [r["ate_mean_mps"] for r in vals], width,
               yerr=[r["ate_std_mps"] for r in vals], label=name)
    ax.set_xticks(np.arange(len(conditions)) + 0.4 - width / 2, list(conditions))
    ax.set_ylabel("ATE [m/s]")
    ax.legend(fontsize=7)
    return {"title": "Ablation: ATE under nominal, payload and pull (Fig. 6)", "table": table,
            "figures": [save_figure(fig, exp.path("ablation_ate.png"))], "csv": [save_csv(exp.path("ablation_ate.csv"), table)]}


KP_VALUES = (10.0, 15.0, 20.0, 25.0, 30.0, 40.0)


def actuator_mismatch(exp: Experiment) -> dict:
    """Fig. 7: trained at Kp = 20, Kd = 0.5; evaluated at Kp in {10, ..., 40} (per-env gains, one rollout)."""
    plt = pyplot()
    n = exp.trials * len(KP_VALUES)
    table = []
    fig, ax = plt.subplots(figsize=(6, 4))
    for name in exp.available():
        ev = exp.load(name, n)
        act = ev.base.sim.actuator
        act.kp_nominal[:] = torch.tensor(KP_VALUES).repeat_interleave(exp.trials).unsqueeze(1).to(act.kp.device)
        tr = run_trial(ev, exp.seconds(10.0), lambda t: (1.0, 0.0, 0.0))
        ate = absolute_tracking_error(tr.command, tr.base_lin_vel, tr.alive)
        rows = [{"variant": name, "kp": value, **block_stats(ate, tr.fell, i, exp.trials)} for i, value in enumerate(KP_VALUES)]
        table += rows
        ax.plot(KP_VALUES, [r["ate_mean_mps"] for r in rows], "o-", label=name)
    ax.axvline(20.0, color="k", ls=":", lw=1)
    ax.set_xlabel("Kp at evaluation [N·m/rad] (trained at 20)")
    ax.set_ylabel("ATE [m/s]")
    ax.legend(fontsize=7)
    return {"title": "Actuator mismatch: Kp sweep (Fig. 7)", "table": table,
            "figures": [save_figure(fig, exp.path("actuator_mismatch.png"))],
            "csv": [save_csv(exp.path("actuator_mismatch.csv"), table)]}


PAYLOADS = tuple(2.5 * k for k in range(9))  # 0 ... 20 kg


def payload(exp: Experiment) -> dict:
    """Fig. 8: SR and ATE for payloads 0-20 kg at v_x = 1 m/s for 10 s; Fig. 9: a payload growing 2.5 -> 10 kg.

    Each payload row also has the share of joint-substeps at the motor torque limit per joint group
    (``at_limit_hip/thigh/calf``, before any fall): where the Go2's limits (knee 45.43 N·m) bind."""
    plt = pyplot()
    n = exp.trials * len(PAYLOADS)
    table, figures, rows = [], [], []
    fig, (ax_sr, ax_ate) = plt.subplots(1, 2, figsize=(10, 4))
    for name in exp.available():
        ev = exp.load(name, n)
        sim = ev.base.sim
        sim.set_payload(torch.tensor(PAYLOADS).repeat_interleave(exp.trials))
        start = sim.actuator.limit_substeps.cpu().numpy().copy()
        tr = run_trial(ev, exp.seconds(10.0), lambda t: (1.0, 0.0, 0.0),
                       record={"limit_substeps": lambda e: e.base.sim.actuator.limit_substeps})
        ate = absolute_tracking_error(tr.command, tr.base_lin_vel, tr.alive)
        names = sim.actuator.layout.joint_names
        block = [{"variant": name, "payload_kg": mass, **block_stats(ate, tr.fell, i, exp.trials),
                  **torque_limit_shares(tr.extra["limit_substeps"], start, tr.alive, names, sim.decimation,
                                        slice(i * exp.trials, (i + 1) * exp.trials))}
                 for i, mass in enumerate(PAYLOADS)]
        table += block
        ax_sr.plot(PAYLOADS, [r["success_rate"] for r in block], "o-", label=name)
        ax_ate.plot(PAYLOADS, [r["ate_mean_mps"] for r in block], "o-", label=name)
    ax_sr.set_xlabel("payload [kg]")
    ax_sr.set_ylabel("success rate")
    ax_ate.set_xlabel("payload [kg]")
    ax_ate.set_ylabel("ATE [m/s]")
    ax_sr.legend(fontsize=7)
    figures.append(save_figure(fig, exp.path("payload_sweep.png")))

    for name in exp.available(("HFPLP-DAAC",)):
        ev = exp.load(name, 1)
        seconds = exp.seconds(12.0)
        steps = (2.5, 5.0, 7.5, 10.0)

        def load_up(e, t):
            mass = steps[min(int(t / (seconds / len(steps))), len(steps) - 1)]
            if float(e.base.sim.payload_mass[0]) != mass:
                e.base.sim.set_payload(torch.tensor([mass]))

        tr = run_trial(ev, seconds, lambda t: (1.0, 0.0, 0.0), on_step=load_up,
                       record={"applied": lambda e: e.base.external_force_base, "estimate": disturbance_estimate,
                               "q_ref": lambda e: e.base.sim.actuator.q_ref[:, FR_LEG],
                               "q": lambda e: e.base.joint_pos[:, FR_LEG]})
        fig, (a1, a2) = plt.subplots(2, 1, figsize=(8, 6), sharex=True)
        a1.plot(tr.time, tr.extra["q"][:, 0, 1], label="FR thigh q")
        a1.plot(tr.time, tr.extra["q_ref"][:, 0, 1], "--", label="FR thigh q_ref")
        a1.set_ylabel("[rad]")
        a2.plot(tr.time, tr.extra["applied"][:, 0, 2], label="payload weight (F_ext z)")
        a2.plot(tr.time, tr.extra["estimate"][:, 0, 2], label="DO estimate")
        a2.set_ylabel("F_z [N]")
        a2.set_xlabel("time [s]")
        for ax in (a1, a2):
            ax.legend(fontsize=7)
        figures.append(save_figure(fig, exp.path("payload_ramp.png")))
        rows = [{"time_s": float(t), "applied_z": float(tr.extra["applied"][i, 0, 2]),
                 "estimate_z": float(tr.extra["estimate"][i, 0, 2])} for i, t in enumerate(tr.time)]
    return {"title": "Payload: success rate and ATE (Fig. 8), growing payload (Fig. 9)", "table": table,
            "figures": figures, "csv": [save_csv(exp.path("payload_sweep.csv"), table)]
            + ([save_csv(exp.path("payload_ramp.csv"), rows)] if rows else [])}
