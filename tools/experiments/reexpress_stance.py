"""How much of HFPLP's "PD error carries the stance" is a choice of representation (issue 18)?

The hybrid actuator's torque, ``clamp(m (tau_ff + Kp (q_ref - q) - Kd qd) + delta_tau)``, reads q_ref and tau_ff only
through ``Kp q_ref + tau_ff``. So a policy's action (q_ref, tau_ff) can be re-expressed at each policy step, with
q_t the joint position then and e = q_ref - q_t, as

    q_ref' = q_t + alpha e,    tau_ff' = tau_ff + Kp0 (1 - alpha) e

and at the gains it assumes (Kp = Kp0) every substep's torque is the same: the same walk, with rms(q_ref - q) times
alpha and more of the torque in tau_ff. Where the joint's real Kp differs from Kp0 (the Kp sweep of the paper's
Fig. 7) the two differ: the re-expressed action's torque moves by (Kp - Kp0) alpha e instead of (Kp - Kp0) e.

This script walks a checkpoint at v_x = 1 m/s on flat ground (the walk test's env) for every ALPHA and every Kp,
with Kp0 the trained Kp, and writes per case the walk error, falls, speed, and the stance legs' rms(q_ref' - q) and
tau_ff share (the joint report's all-legs stance row). The policy sees its own actions (the observation's last
action), as trained; only the actuator's inputs change. A position policy (DreamWaQ) runs on the same actuator law
with tau_ff = 0, so it can be re-expressed the same way: a deploy loop that may send a feed-forward torque (the Go2's
motor command has one) gives it one.

Usage:
    python tools/experiments/reexpress_stance.py OUT.csv CHECKPOINT [CHECKPOINT ...] [--alphas 1,0.5,0.25]
        [--kps 10,20,40] [--num-envs 16] [--seconds 10]
"""

from __future__ import annotations

import argparse
import os
import sys

from hfplp_newton.deploy import reexpress_targets

__all__ = ["main", "parse_fractions"]


def parse_fractions(text: str, name: str, low: float, high: float) -> list[float]:
    """Comma-separated numbers in [low, high], in order, without repeats; a bad one is named."""
    values = []
    for part in text.split(","):
        try:
            value = float(part)
        except ValueError:
            raise ValueError(f"--{name}: {part!r} is not a number") from None
        if not low <= value <= high:
            raise ValueError(f"--{name}: {value} is outside [{low}, {high}]")
        if value in values:
            raise ValueError(f"--{name}: {value} is given twice")
        values.append(value)
    return values


def _patch(actuator, base, alpha: float, kp0) -> None:
    """Make ``actuator.apply_actions`` write the re-expressed targets (with ``base``'s joint positions then)."""
    apply = actuator.apply_actions

    def apply_reexpressed(actions):
        apply(actions)
        if actuator.cfg.mode != "hybrid":  # a position policy: no tau_ff of its own (apply_actions leaves it)
            actuator.tau_ff.zero_()
        q_ref, tau_ff = reexpress_targets(actuator.q_ref, actuator.tau_ff, base.joint_pos, alpha, kp0)
        actuator.q_ref.copy_(q_ref)
        actuator.tau_ff.copy_(tau_ff)

    actuator.apply_actions = apply_reexpressed


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("out", help="CSV to write")
    p.add_argument("checkpoints", nargs="+", help="run directories or checkpoints (HFPLP or DreamWaQ)")
    p.add_argument("--alphas", default="1,0.5,0.25", help="fractions of the PD error kept (1: as trained)")
    p.add_argument("--kps", default="10,20,40", help="the joints' Kp [N·m/rad] at evaluation")
    p.add_argument("--num-envs", type=int, default=16)
    p.add_argument("--seconds", type=float, default=10.0)
    p.add_argument("--settle", type=float, default=1.0)
    p.add_argument("--device", default="cpu")
    args = p.parse_args(argv)
    try:
        alphas = parse_fractions(args.alphas, "alphas", 0.0, 1.0)
        kps = parse_fractions(args.kps, "kps", 1.0, 200.0)
    except ValueError as err:
        p.error(str(err))
    for path in args.checkpoints:
        if not os.path.exists(path):
            p.error(f"no checkpoint {path}")

    from hfplp_newton.evaluation.common import save_csv
    from hfplp_newton.evaluation.joint_report import stance_row
    from hfplp_newton.rl.policy import load_policy
    from hfplp_newton.tools.play import JointSamples, flat_walk_env, walk_rollout

    rows = []
    for path in args.checkpoints:
        for alpha in alphas:
            for kp in kps:
                ns = argparse.Namespace(checkpoint=path, settle=args.settle, seconds=args.seconds, device=args.device,
                                        num_envs=args.num_envs, seed=0, overrides=[], command=None)
                cfg, ckpt, env, device = flat_walk_env(ns)
                policy, _ = load_policy(cfg, ckpt, env, device)
                base = getattr(env, "env", env)
                act = base.sim.actuator
                kp0 = act.kp_nominal.clone()  # the trained gains: what a deploy loop assumes
                act.kp_nominal.fill_(kp)
                act.kp.fill_(kp)
                _patch(act, base, alpha, kp0)
                joints = JointSamples(env, cfg)
                err, falls, speed = walk_rollout(env, policy, int(round(args.seconds / env.dt)),
                                             settle=int(round(args.settle / env.dt)), joints=joints)
                stance = stance_row(joints.report()[0])
                rows.append({"checkpoint": path, "alpha": alpha, "kp": kp, "vel_tracking_error_mps": err,
                             "falls": falls, "speed_mps": speed, "stance_rms_q_err_rad": stance["rms_q_err_rad"],
                             "stance_tau_ff_share": stance["tau_ff_share"]})
                print(f"[reexpress] {path} alpha {alpha:.2f} Kp {kp:4.0f}: error {err:.3f} m/s, speed {speed:.3f}, "
                      f"{falls} falls, stance rms {stance['rms_q_err_rad']:.3f} rad, tau_ff share "
                      f"{stance['tau_ff_share']:.1%}", flush=True)
    save_csv(args.out, rows)
    print(f"[reexpress] wrote {args.out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
