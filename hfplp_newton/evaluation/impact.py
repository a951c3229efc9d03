"""Table I: a weight on a rope swings into the robot's side while it walks at v_x = 1 m/s.

The pendulum is a real body of the scene (``scenes/impact_pendulum.usda``, added to every world as a
prop): a bob on a 1 m rope hinged 3 m ahead of the spawn point, above the robot's path. It is held at
60 degrees to the robot's left and released when the robot is one swing time away from the hinge,
so it strikes the robot's side near the bottom of its arc. The bob's mass is set per env.

A trial counts as a hit when the bob loses over a third of its swing energy in its first swing
after release: a free swing reaches -60 degrees on the far side, a strike stops or throws it back
(``HIT_ANGLE``). A robot that drifts off the path is not struck; SR over such trials says nothing.
A reference block (weight 0 in the table) keeps the bob held for the whole trial: no strike, so its
LD is the policy's own drift, which the LD under impact is to be read against (``ld_minus_drift_m``).

A fall is the env's own rule: a termination shape touching the terrain, the tilt limit or a low
base (``env.terminations``). The bob's strike on the base is the disturbance, not a fall.
"""

from __future__ import annotations

import math

import numpy as np
import torch

from .common import Experiment, mean_std, pyplot, save_csv, save_figure
from .metrics import absolute_tracking_error, lateral_displacement, success_rate
from .rollout import run_trial

__all__ = ["HIT_ANGLE", "WEIGHTS", "impact", "swing_time"]

WEIGHTS = (2.5, 5.0, 7.5, 10.0)
HOLD_ANGLE = math.radians(60.0)
ROPE = 1.0
HINGE_X = 3.0
HIT_ANGLE = -0.8 * HOLD_ANGLE
"""A first swing that stays above this hinge angle [rad] lost energy to a strike (free: -HOLD_ANGLE)."""


def swing_time(angle: float, length: float = ROPE, g: float = 9.81, dt: float = 1e-4) -> float:
    """Time [s] for a pendulum released at ``angle`` [rad] to reach the bottom (integrated, not small-angle)."""
    theta, omega, t = angle, 0.0, 0.0
    while theta > 0.0:
        omega -= g / length * math.sin(theta) * dt
        theta += omega * dt
        t += dt
    return t


def _set_bob_mass(sim, masses: torch.Tensor) -> None:
    import newton

    bob = sim.layout.body_stride - 1  # the prop's body follows the robot's
    mass = sim.body_mass
    scale = (masses.to(mass.device) / mass[:, bob]).unsqueeze(-1)
    inertia = torch.as_tensor(sim.model.body_inertia.numpy()).view(sim.num_envs, -1, 3, 3)
    inertia[:, bob] *= scale.cpu().unsqueeze(-1)
    sim.model.body_inertia.assign(inertia.view(-1, 3, 3).numpy())
    mass[:, bob] = masses.to(mass.device)
    sim.body_inv_mass[:, bob] = 1.0 / masses.to(mass.device)
    sim.solver.notify_model_changed(newton.ModelFlags.BODY_INERTIAL_PROPERTIES)


def impact(exp: Experiment) -> dict:
    """SR, ATE and LD of each variant for bob masses 2.5 / 5 / 7.5 / 10 kg, ``2 x exp.trials`` trials each."""
    plt = pyplot()
    trials = 2 * exp.trials  # the paper's 10 trials at the default 5
    blocks = (0.0, *WEIGHTS)  # 0: the reference, bob held throughout
    n = trials * len(blocks)
    t_swing = swing_time(HOLD_ANGLE)
    extra = ['env.props.scenes=["impact_pendulum.usda"]']  # a fall: the env's rule (terrain contact, tilt, low base)
    table, rows = [], []
    fig, ax = plt.subplots(figsize=(6, 4))
    for name in exp.available():
        ev = exp.load(name, n, extra=extra)
        sim = ev.base.sim
        hinge = sim.layout.coord_stride - 1
        _set_bob_mass(sim, torch.tensor([w or WEIGHTS[0] for w in blocks]).repeat_interleave(trials))
        reference = (torch.arange(n) < trials).to(ev.base.device)
        spawn_x = ev.base.env_origins[:, 0].clone()
        # trigger a little later for each trial, so the strikes land at spread points of the gait cycle
        jitter = torch.linspace(0.0, 0.1, trials).repeat(len(blocks)).to(ev.base.device)
        released_at = torch.full((n,), math.inf, device=ev.base.device)  # inf while the bob is held
        swing_min = torch.zeros(n, device=ev.base.device)

        def hold_then_release(e, t):
            # the bob starts held (raised at the first step), however close the robot spawns
            arrive = ((e.base.base_pos[:, 0] - spawn_x) >= HINGE_X - 1.0 * (t_swing - jitter)) & (t > 0.0)
            released_at[torch.isinf(released_at) & arrive & ~reference] = t
            held = torch.isinf(released_at)
            first_swing = (t >= released_at) & (t <= released_at + 2.5 * t_swing)
            swing_min.copy_(torch.where(first_swing, torch.minimum(swing_min, sim.joint_q[:, hinge]), swing_min))
            if bool(held.any()):
                q, qd = sim.joint_q.clone(), sim.joint_qd.clone()
                q[:, hinge] = HOLD_ANGLE
                qd[:, -1] = 0.0
                sim.write_state(held, q, qd)

        tr = run_trial(ev, exp.seconds(8.0), lambda t: (1.0, 0.0, 0.0), on_step=hold_then_release)
        ate = absolute_tracking_error(tr.command, tr.base_lin_vel, tr.alive)
        start = tr.base_pos[0, :, :2]
        ld = lateral_displacement(tr.base_pos[..., :2], start, np.tile([1.0, 0.0], (n, 1)))
        hit = (torch.isfinite(released_at) & (swing_min > HIT_ANGLE)).cpu().numpy()  # a held bob strikes nothing
        srs, drift = [], float("nan")
        for i, w in enumerate(blocks):
            sl = slice(i * trials, (i + 1) * trials)
            ok = ~tr.fell[sl]
            m_ate, s_ate = mean_std(ate[sl][ok])
            m_ld, s_ld = mean_std(ld[sl][ok])
            if w == 0.0:
                drift = m_ld  # the policy's own drift, with the bob held
            srs.append(success_rate(tr.fell[sl]))
            struck = hit[sl]
            struck_sr = success_rate(tr.fell[sl][struck]) if struck.any() else float("nan")
            table.append({"variant": name, "weight_kg": w, "hit_rate": float(struck.mean()),
                          "success_rate": srs[-1], "struck_success_rate": struck_sr, "ate_mean_mps": round(m_ate, 3),
                          "ate_std_mps": round(s_ate, 3), "ld_mean_m": round(m_ld, 3), "ld_std_m": round(s_ld, 3),
                          "ld_minus_drift_m": round(m_ld - drift, 3)})
        rows += [{"variant": name, "weight_kg": blocks[k // trials], "trial": k % trials, "hit": bool(hit[k]),
                  "swing_min_rad": float(swing_min[k]), "fell": bool(tr.fell[k]), "ate_mps": float(ate[k]), "ld_m": float(ld[k])} for k in range(n)]
        ax.plot(blocks, srs, "o-", label=name)
    ax.set_xlabel("pendulum weight [kg] (0: no strike)")
    ax.set_ylabel("success rate")
    ax.legend(fontsize=7)
    return {"title": "Impact disturbance: swinging weight (Table I)", "table": table,
            "figures": [save_figure(fig, exp.path("impact.png"))], "csv": [save_csv(exp.path("impact.csv"), rows)]}
