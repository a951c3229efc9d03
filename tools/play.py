"""Roll out a trained policy deterministically; report tracking error and falls; record USD or MP4.

Examples:
    hfplp-play logs/hfplp/<run> --num-envs 16 --seconds 20
    hfplp-play logs/hfplp/<run>/model_1499.pt --command 1.0 0.0 0.0 --usd walk.usda
    hfplp-play logs/hfplp/<run> --set env.terrain.kind=plane --mp4 walk.mp4
    hfplp-play logs/hfplp/<run> --joint-report joints.csv     # who carries the stance: tau_ff or the PD error
    hfplp-play logs/hfplp/<run> --reward-report rewards.csv   # each reward term, and how often the clip binds
"""

from __future__ import annotations

import argparse
import os
import statistics
import sys
import tempfile

__all__ = ["JointSamples", "flat_walk_env", "main", "play", "walk_rollout"]


def parse_args(argv: list[str] | None = None) -> argparse.Namespace:
    p = argparse.ArgumentParser(prog="hfplp-play", description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("checkpoint", help="checkpoint file or run directory (newest checkpoint)")
    p.add_argument("--num-envs", type=int, default=16)
    p.add_argument("--seconds", type=float, default=20.0)
    p.add_argument("--device", default="auto")
    p.add_argument("--seed", type=int, default=None)
    p.add_argument("--command", type=float, nargs=3, metavar=("VX", "VY", "YAW"), default=None,
                   help="hold this velocity command [m/s, m/s, rad/s] instead of random ones")
    p.add_argument("--set", dest="overrides", action="append", default=[], metavar="KEY=VALUE")
    p.add_argument("--usd", default=None, help="record the rollout as a USD animation (usdview, Omniverse)")
    p.add_argument("--mp4", default=None, help="record an MP4 (needs an OpenGL context and imageio[ffmpeg])")
    p.add_argument("--fps", type=int, default=50)
    p.add_argument("--walk-test", metavar="CSV", default=None,
                   help="evaluate every checkpoint of the run on flat ground at --command (default 1 0 0) "
                        "and write the time-to-walk table, with the stance legs' rms(q_ref - q) and tau_ff share")
    p.add_argument("--walk-threshold", type=float, default=0.2, help="tracking error that counts as walking [m/s]")
    p.add_argument("--settle", type=float, default=1.0, help="walk and joint tests: seconds of start-up left out")
    p.add_argument("--joint-report", metavar="CSV", default=None,
                   help="walk on flat ground at --command (default 1 0 0) and report, per leg and for stance and swing, "
                        "rms(q_ref - q) and the share of the joint torque from tau_ff vs the PD term")
    p.add_argument("--reward-report", metavar="CSV", default=None,
                   help="under the run's own training conditions, each reward term per second with the policy's "
                        "mean action and with sampled actions, and the share of steps the clip at zero binds")
    return p.parse_args(argv)


class _UsdRecorder:
    """Newton's USD viewer writing to a temporary file that replaces the target on close."""

    def __init__(self, path: str, model, fps: int, frames: int):
        import newton

        self.path = os.path.abspath(path)
        fd, self.tmp = tempfile.mkstemp(suffix=".usda", dir=os.path.dirname(self.path) or ".")
        os.close(fd)
        os.unlink(self.tmp)
        self.viewer = newton.viewer.ViewerUSD(self.tmp, fps=fps, up_axis="Z", num_frames=frames)
        self.viewer.set_model(model)

    def frame(self, t: float, state) -> None:
        self.viewer.begin_frame(t)
        self.viewer.log_state(state)
        self.viewer.end_frame()

    def close(self) -> None:
        self.viewer.close()
        os.replace(self.tmp, self.path)


class _Mp4Recorder:
    def __init__(self, path: str, model, fps: int):
        try:
            import imageio.v2 as imageio
            import newton

            self.viewer = newton.viewer.ViewerGL(width=1280, height=720, headless=True)
        except Exception as err:
            raise RuntimeError(f"--mp4 needs an OpenGL context and imageio[ffmpeg]: {err}") from err
        self.viewer.set_model(model)
        self.path = os.path.abspath(path)
        fd, self.tmp = tempfile.mkstemp(suffix=".mp4", dir=os.path.dirname(self.path) or ".")
        os.close(fd)
        self.writer = imageio.get_writer(self.tmp, fps=fps)

    def frame(self, t: float, state) -> None:
        self.viewer.begin_frame(t)
        self.viewer.log_state(state)
        self.viewer.end_frame()
        self.writer.append_data(self.viewer.get_frame().numpy())

    def close(self) -> None:
        self.writer.close()
        os.replace(self.tmp, self.path)


def _run_env_and_policy(args: argparse.Namespace):
    """The env of ``args.checkpoint``'s run as trained (``--set`` changes it; ``--num-envs``, ``--seed``) and
    its deterministic policy; a DAAC run plays on its frozen base policy. Returns
    ``(cfg, checkpoint file, env, policy, runner)``."""
    from hfplp_newton.device import resolve_device
    from hfplp_newton.rl.policy import load_policy, load_run_config
    from hfplp_newton.tasks import make_env

    if args.num_envs < 1 or args.seconds <= 0:
        raise ValueError(f"--num-envs and --seconds must be positive, got {args.num_envs} and {args.seconds}")
    device = resolve_device(args.device)
    cfg, ckpt = load_run_config(args.checkpoint, args.overrides, device)
    cfg.env.num_envs = args.num_envs
    if args.seed is not None:
        cfg.env.seed = args.seed
    env = make_env(cfg, device)
    policy, runner = load_policy(cfg, ckpt, env, device)
    return cfg, ckpt, env, policy, runner


def play(args: argparse.Namespace) -> dict:
    import torch

    _, ckpt, env, policy, _ = _run_env_and_policy(args)
    if args.command is not None:
        env.commands_manager.set_fixed(torch.tensor(args.command))
    steps = int(round(args.seconds / env.dt))
    recorders = []
    if args.usd:
        recorders.append(_UsdRecorder(args.usd, env.sim.model, args.fps, steps))
    if args.mp4:
        recorders.append(_Mp4Recorder(args.mp4, env.sim.model, args.fps))

    err, falls, _ = walk_rollout(env, policy, steps, recorders, every=max(int(round(1.0 / (args.fps * env.dt))), 1))
    for r in recorders:
        r.close()
    return {
        "checkpoint": ckpt,
        "envs": env.num_envs,
        "seconds": steps * env.dt,
        "vel_tracking_error_mps": err,
        "falls": falls,
        "recorded": [p for p in (args.usd, args.mp4) if p],
    }


def walk_rollout(env, policy, steps: int, recorders=(), every: int = 1, settle: int = 0, joints=None) -> tuple[float, int, float]:
    """Roll ``policy`` out for ``steps`` from a reset; ``joints`` (a :class:`JointSamples`) collects the
    joint report's inputs over the steps after ``settle``.

    Returns:
        The mean of |v_cmd - v_xy| [m/s] over the steps after the first ``settle`` (the start from
        standstill), the number of falls, and the mean speed along the command over the same steps [m/s]
        (above the command's speed: an overshoot; the error alone cannot tell one from a deficit).
    """
    import torch
    from tensordict import TensorDict

    obs = env.reset()
    err_sum = torch.zeros(env.num_envs, device=env.device)
    speed_sum = torch.zeros(env.num_envs, device=env.device)
    falls = torch.zeros(env.num_envs, dtype=torch.long, device=env.device)
    with torch.inference_mode():
        for k in range(steps):
            actions = policy(TensorDict(dict(obs), batch_size=[env.num_envs]))
            obs, _, done, extras = env.step(actions)
            fell = done & ~extras["time_outs"]
            if k >= settle:
                err_sum += (env.commands[:, :2] - env.base_lin_vel[:, :2]).norm(dim=1)
                heading = torch.nn.functional.normalize(env.commands[:, :2], dim=1)  # zero for a zero command
                speed_sum += (heading * env.base_lin_vel[:, :2]).sum(dim=1)
            if joints is not None:
                joints.add(fell, keep=k >= settle)
            falls += fell.long()
            if k % every == 0:
                for r in recorders:
                    r.frame(k * env.dt, env.sim.state)
    kept = max(steps - settle, 1)
    return float((err_sum / kept).mean()), int(falls.sum()), float((speed_sum / kept).mean())


class JointSamples:
    """The inputs of :func:`hfplp_newton.evaluation.joint_report.joint_report` over a rollout: every env
    at every kept step, valid until the env's first fall. For a DAAC run the feed-forward torque
    includes DAAC's compensation (Eq. 9)."""

    KEYS = ("q_ref", "q", "qd", "tau_ff", "kp", "kd", "stance", "valid")

    def __init__(self, env, cfg):
        import torch

        self.base = getattr(env, "env", env)  # a DAAC env wraps the locomotion env
        self.legs = [name.rsplit("/", 1)[-1] for name in cfg.env.robot.foot_shapes]
        self.up = torch.ones(self.base.num_envs, dtype=torch.bool, device=self.base.device)
        self.first_fall_step = torch.full((self.base.num_envs,), -1, dtype=torch.long, device=self.base.device)
        self.steps = 0
        self.rec = {k: [] for k in self.KEYS}

    def add(self, fell, keep: bool) -> None:
        self.first_fall_step.masked_fill_(self.up & fell, self.steps)  # no host read
        self.up &= ~fell
        self.steps += 1
        if keep:
            b, act = self.base, self.base.sim.actuator
            values = (act.q_ref, b.joint_pos, b.joint_vel, act.tau_ff + act.delta_tau, act.kp, act.kd, b.foot_contact, self.up)
            for key, value in zip(self.KEYS, values, strict=True):
                self.rec[key].append(value.clone())  # on the device: no host sync per step

    @property
    def fallen(self) -> int:
        return int((~self.up).sum())

    def first_fall_times(self) -> list[float]:
        """Each fallen env's time of its first fall [s from the reset], sorted."""
        steps = self.first_fall_step[self.first_fall_step >= 0]
        return sorted(float(t) for t in ((steps + 1) * self.base.dt).tolist())

    def report(self) -> tuple[list[dict], int]:
        """The report's rows and the number of samples they cover."""
        import torch

        from hfplp_newton.evaluation.joint_report import joint_report, joint_types, leg_of_joints

        data = {k: torch.stack(v).cpu().numpy() for k, v in self.rec.items()}  # (steps, envs, ...)
        act, names = self.base.sim.actuator, self.base.sim.actuator.layout.joint_names
        rows = joint_report(**data, leg_of_joint=leg_of_joints(names, self.legs), leg_names=self.legs,
                            tau_offset=act.tau_offset.cpu().numpy(), joint_type=joint_types(names, self.legs))
        return rows, int(data["valid"].sum())


def flat_walk_env(args: argparse.Namespace):
    """The env of ``args.checkpoint``'s run on flat ground, nominal and without disturbances, holding
    ``--command`` (default v_x = 1 m/s): the walk test's and the joint report's. Returns
    ``(cfg, checkpoint file, env, device)``."""
    import torch

    from hfplp_newton.device import resolve_device
    from hfplp_newton.evaluation.rollout import nominal_overrides
    from hfplp_newton.rl.policy import load_run_config
    from hfplp_newton.tasks import make_env

    if not 0.0 <= args.settle < args.seconds:
        raise ValueError(f"--settle must be in [0, --seconds), got {args.settle} with --seconds {args.seconds}")
    device = resolve_device(args.device)
    cfg, ckpt = load_run_config(args.checkpoint, [*nominal_overrides(args.num_envs, args.seed or 0), *args.overrides], device)
    env = make_env(cfg, device)
    env.commands_manager.set_fixed(torch.tensor(args.command or [1.0, 0.0, 0.0]))
    return cfg, ckpt, env, device


def walk_test(args: argparse.Namespace) -> list[dict]:
    """Every checkpoint of a run on flat ground at ``--command`` (default v_x = 1 m/s), without disturbances,
    each in an env of its own: a row is the same whichever checkpoints come before it (an env reused across
    them carries its generator, and some simulation state, from one rollout into the next).

    Returns one row per checkpoint: iteration, the run's wall time there, tracking error (after the
    first ``--settle`` seconds, the start from standstill), the mean speed along the command, falls, whether it walks (error below
    ``--walk-threshold`` and no falls), and the stance legs' rms(q_ref - q) and tau_ff share of the
    same walk (the joint report's ``all`` / ``stance`` row). Time-to-walk is the first walking row.
    """
    from hfplp_newton.evaluation.joint_report import stance_row
    from hfplp_newton.rl.logging import read_progress
    from hfplp_newton.rl.policy import load_policy
    from hfplp_newton.rl.runner import list_checkpoints

    run_dir = args.checkpoint
    if not os.path.isdir(run_dir):
        raise ValueError(f"--walk-test needs a run directory, got {run_dir!r}")
    found = list_checkpoints(run_dir)
    wall = {int(r["iteration"]): r["wall_time_s"] for r in read_progress(os.path.join(run_dir, "progress.csv"))}
    rows = []
    for iteration, path in found:
        cfg, _, env, device = flat_walk_env(args)
        steps = int(round(args.seconds / env.dt))
        policy, _ = load_policy(cfg, path, env, device)
        joints = JointSamples(env, cfg)
        err, falls, speed = walk_rollout(env, policy, steps, settle=int(round(args.settle / env.dt)), joints=joints)
        stance = stance_row(joints.report()[0])
        walks = err < args.walk_threshold and falls == 0
        first = joints.first_fall_times()
        median = statistics.median(first) if first else float("nan")
        rows.append({"iteration": iteration, "wall_time_s": wall.get(iteration, float("nan")),
                     "vel_tracking_error_mps": err, "falls": falls, "walks": int(walks),
                     "stance_rms_q_err_rad": stance["rms_q_err_rad"], "stance_tau_ff_share": stance["tau_ff_share"],
                     "speed_mps": speed, "median_first_fall_s": median})
        fell_at = f" (first falls at {first[0]:.2f}-{first[-1]:.2f} s, median {median:.2f})" if first else ""
        print(f"[hfplp-play] iteration {iteration:5d} ({rows[-1]['wall_time_s']:7.1f} s): "
              f"error {err:.3f} m/s, speed {speed:.3f} m/s, {falls} falls{fell_at}, stance rms(q_ref-q) "
              f"{stance['rms_q_err_rad']:.3f} rad, tau_ff share {stance['tau_ff_share']:.1%}{'  <- walks' if walks else ''}",
              flush=True)
    return rows


def joint_report(args: argparse.Namespace) -> list[dict]:
    """:func:`hfplp_newton.evaluation.joint_report.joint_report` of a walk at ``--command`` on flat ground,
    without disturbances, over the steps after ``--settle`` and before any fall (the walk test's rollout).
    For a DAAC run the feed-forward torque includes DAAC's compensation (Eq. 9)."""
    from hfplp_newton.rl.policy import load_policy

    cfg, ckpt, env, device = flat_walk_env(args)
    policy, _ = load_policy(cfg, ckpt, env, device)
    joints = JointSamples(env, cfg)
    walk_rollout(env, policy, int(round(args.seconds / env.dt)), settle=int(round(args.settle / env.dt)), joints=joints)
    rows, samples = joints.report()
    print(f"[hfplp-play] joint report of {ckpt} ({samples} samples, {joints.fallen} of {joints.base.num_envs} envs fell)")
    print(f"  {'leg':5s} {'joint':6s} {'phase':6s} {'rms(q_ref-q)':>12s} {'|tau_ff|':>9s} {'|tau_pd|':>9s} {'tau_ff share':>12s} "
          f"{'|offset|':>9s} {'phase-locked':>12s} {'residual':>10s} {'lead (R2)':>12s}")
    for r in rows:
        print(f"  {r['leg']:5s} {r['joint']:6s} {r['phase']:6s} {r['rms_q_err_rad']:10.3f} rad {r['mean_abs_tau_ff_Nm']:7.2f} Nm "
              f"{r['mean_abs_tau_pd_Nm']:7.2f} Nm {r['tau_ff_share']:11.1%} {r['mean_abs_tau_offset_Nm']:7.2f} Nm "
              f"{r['phase_locked_rms_rad']:8.3f} rad {r['residual_rms_rad']:6.3f} rad {r['lead_s']:6.3f} s ({r['lead_r2']:.2f})")
    return rows


def reward_report(args: argparse.Namespace) -> list[dict]:
    """:func:`hfplp_newton.evaluation.reward_report.reward_breakdown` of ``args.checkpoint`` in its run's env
    (terrain, commands, randomization and forces as trained; ``--set`` changes them), once with the
    policy's mean action and once with actions sampled as PPO samples them. A weight curriculum
    (``env.rewards.ramp_steps``) starts from zero in this fresh env."""
    from tensordict import TensorDict

    from hfplp_newton.env import LocomotionEnv
    from hfplp_newton.evaluation.reward_report import reward_breakdown

    cfg, ckpt, env, policy, runner = _run_env_and_policy(args)
    steps = int(round(args.seconds / env.dt))

    def batch(obs):
        return TensorDict(dict(obs), batch_size=[env.num_envs])

    passes_mean = isinstance(env, LocomotionEnv) and env.uses_action_mean  # as the runner does in training

    def sample(obs):  # as rsl-rl's PPO.act, with the mean the terms on the mean action charge
        actor = runner.alg.actor
        return actor(batch(obs), stochastic_output=True), actor.output_mean if passes_mean else None

    modes = {"mean_action": reward_breakdown(env, lambda obs: (policy(batch(obs)), None), steps),
             "sampled": reward_breakdown(env, sample, steps)}
    weights = cfg.env.rewards.weights
    rows = [{"term": term, "weight": weights.get(term, float("nan")),
             **{f"{mode}_per_s": values[term] for mode, values in modes.items()}} for term in modes["mean_action"]]
    print(f"[hfplp-play] reward report of {ckpt} ({env.num_envs} envs x {steps * env.dt:.1f} s, per second of episode)")
    print(f"  {'term':22s} {'weight':>9s} {'mean action':>12s} {'sampled':>10s}")
    for r in rows:
        print(f"  {r['term']:22s} {r['weight']:9.3g} {r['mean_action_per_s']:12.4f} {r['sampled_per_s']:10.4f}")
    return rows


WALK_COLUMNS = ("iteration", "wall_time_s", "vel_tracking_error_mps", "falls", "walks", "stance_rms_q_err_rad",
                "stance_tau_ff_share", "speed_mps", "median_first_fall_s")
# tables written before the stance (2026-12-18), speed and first-fall (2026-12-25) columns
_EARLIER_WALK_COLUMNS = (WALK_COLUMNS[:5], WALK_COLUMNS[:7], WALK_COLUMNS[:8])


def _read_walk_table(path: str) -> list[dict]:
    """The rows of an earlier ``--walk-test`` table at ``path`` (none if there is no file); a table
    without the stance columns gets NaN there.

    Raises:
        ValueError: If the file is not a walk-test table.
    """
    import csv

    if not os.path.isfile(path):
        return []
    with open(path, newline="") as f:
        reader = csv.DictReader(f)
        rows = list(reader)
        if tuple(reader.fieldnames or ()) not in (WALK_COLUMNS, *_EARLIER_WALK_COLUMNS):
            raise ValueError(f"--walk-test {path!r} exists with columns {reader.fieldnames}, not a walk-test table "
                             f"({', '.join(WALK_COLUMNS)}); give another path")
    return [{c: r.get(c) or "nan" for c in WALK_COLUMNS} for r in rows]


def _report_walk_test(args: argparse.Namespace, rows: list[dict], earlier: list[dict]) -> int:
    from hfplp_newton.evaluation.common import save_csv

    tested = {r["iteration"] for r in rows}
    # rows of checkpoints no longer in the run (pruned, moved) stay: the table is the run's history
    kept = [r for r in earlier if int(r["iteration"]) not in tested]
    rows = sorted(kept + rows, key=lambda r: int(r["iteration"]))
    save_csv(args.walk_test, rows)  # columns in WALK_COLUMNS order: walk_test's rows and the file's header
    if kept:
        print(f"[hfplp-play] kept {len(kept)} earlier rows of {args.walk_test} (checkpoints no longer in the run)")
    first = next((r for r in rows if int(r["walks"])), None)
    if first is None:
        print(f"[hfplp-play] no checkpoint walks yet (error < {args.walk_threshold} m/s, no falls); wrote {args.walk_test}")
    else:
        print(f"[hfplp-play] walks from iteration {first['iteration']} at {float(first['wall_time_s']):.0f} s of training; "
              f"wrote {args.walk_test}")
    return 0


def main(argv: list[str] | None = None) -> int:
    from hfplp_newton.config import ConfigError

    args = parse_args(argv)
    try:
        if args.walk_test:
            earlier = _read_walk_table(args.walk_test)  # before the rollouts: a wrong path fails at once
            return _report_walk_test(args, walk_test(args), earlier)
        if args.joint_report:
            from hfplp_newton.evaluation.common import save_csv

            save_csv(args.joint_report, joint_report(args))
            print(f"[hfplp-play] wrote {args.joint_report}")
            return 0
        if args.reward_report:
            from hfplp_newton.evaluation.common import save_csv

            save_csv(args.reward_report, reward_report(args))
            print(f"[hfplp-play] wrote {args.reward_report}")
            return 0
        result = play(args)
    except (ConfigError, FileNotFoundError, ValueError, RuntimeError) as err:
        print(f"hfplp-play: error: {err}", file=sys.stderr)
        return 2
    print(
        f"[hfplp-play] {result['envs']} envs x {result['seconds']:.1f} s: velocity tracking error "
        f"{result['vel_tracking_error_mps']:.3f} m/s, {result['falls']} falls"
    )
    for path in result["recorded"]:
        print(f"[hfplp-play] wrote {path}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
