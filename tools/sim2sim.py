"""Sim-to-sim: run an exported policy in CPU MuJoCo on an MJCF through the deploy loop.

The loop (``hfplp_newton.deploy``) is what a robot would run: observation history from the IMU and
joint encoders, the exported policy, and the hybrid actuator law at every physics substep. The
default MJCF is the Menagerie Go2 as shipped (joint damping, friction loss, its own contacts), with a
ground plane added; nothing of it is changed to match the training scene.

Examples:
    hfplp-export checkpoints/hfplp_rough_dist --out exported/hfplp
    hfplp-sim2sim exported/hfplp --scenario walk --command 1 0 0
    hfplp-sim2sim exported/hfplp --scenario push --push 40 --mp4 push.mp4   # MUJOCO_GL=egl or osmesa
    hfplp-sim2sim exported/hfplp --scenario all --csv sim2sim.csv
    hfplp-sim2sim exported/hfplp --viewer                                    # interactive mujoco.viewer

Scenarios (each from the MJCF's "home" keyframe, or the policy's default pose):
    stand    zero command for --seconds
    walk     --command (default v_x = 1 m/s)
    push     v_x = 0.5 m/s, a lateral force of --push N (+y: to the robot's left) on the base for 1 s from
             t = --push-at (3 s); --push-trials K pushes from both sides at K starts 0.1 s apart (2K rows),
             as the stance a push meets decides what it does
    payload  --command with --payload kg added to the base
"""

from __future__ import annotations

import argparse
import os
import sys

from hfplp_newton.leg_kinematics import CONTACT_FORCE_THRESHOLD

__all__ = ["MAX_PUSH_TRIALS", "PUSH_AT_S", "PUSH_S", "PUSH_TRIAL_STEP_S", "SCENARIOS", "SWEEPS", "main", "push_trials",
           "run_scenario", "run_sweep"]

SCENARIOS = ("stand", "walk", "push", "payload")
SWEEPS = {
    "payload": ("payload", tuple(2.5 * k for k in range(9))),
    "kp": ("walk", (10.0, 15.0, 20.0, 25.0, 30.0, 40.0)),
    "push": ("push", (0.0, 20.0, 40.0, 60.0, 80.0, 100.0)),
}
"""Sweep -> (the scenario it varies, its values: payload [kg], Kp [N·m/rad], push [N])."""
DEFAULT_MJCF = os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "scenes", "go2_mjcf", "go2.xml")
PUSH_AT_S = 3.0
"""When the push scenario's 1-s push starts [s]."""
PUSH_S = 1.0
PUSH_TRIAL_STEP_S = 0.1
"""Seconds between the starts of ``--push-trials``: 4 trials span 0.4 s, a trot's two stances at 0.5 m/s
(one gait cycle is about 0.54 s for an HFPLP policy there)."""
MAX_PUSH_TRIALS = 4
SETTLE_S = 1.0
"""Seconds of start-up left out of the tracking error."""


def parse_args(argv: list[str] | None = None) -> argparse.Namespace:
    p = argparse.ArgumentParser(prog="hfplp-sim2sim", description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("exported", help="folder of hfplp-export (deploy.json and policy.pt or policy.onnx)")
    p.add_argument("--mjcf", default=None, help="robot MJCF (default: the shipped Menagerie Go2, unmodified)")
    p.add_argument("--policy", default=None, help="policy file in the folder (default: policy.pt, else policy.onnx)")
    p.add_argument("--scenario", nargs="+", default=["walk"], choices=[*SCENARIOS, "all"])
    p.add_argument("--command", type=float, nargs=3, metavar=("VX", "VY", "YAW"), default=[1.0, 0.0, 0.0])
    p.add_argument("--seconds", type=float, default=10.0)
    p.add_argument("--push", type=float, default=40.0,
                   help="push scenario: lateral force on the base [N], + to the robot's left, - to its right")
    p.add_argument("--push-at", type=float, default=PUSH_AT_S, help="push scenario: when the push starts [s]")
    p.add_argument("--push-trials", type=int, default=1,
                   help=f"push scenario and sweep: push from both sides at this many starts (1-{MAX_PUSH_TRIALS}), "
                        f"{PUSH_TRIAL_STEP_S} s apart from --push-at; 1: the one push of --push")
    p.add_argument("--payload", type=float, default=5.0, help="payload scenario: mass added to the base [kg]")
    p.add_argument("--kp", type=float, default=None, help="deploy with this Kp [N·m/rad] instead of the trained one")
    p.add_argument("--pd-fraction", type=float, default=1.0,
                   help="the share (0, 1] of the policy's PD error the motors see; the rest goes to the feed-forward "
                        "torque at the trained Kp: the same torque at that Kp, alpha of the change at another "
                        "(hfplp_newton.deploy.DeployController)")
    p.add_argument("--sweep", choices=sorted(SWEEPS), default=None,
                   help="instead of --scenario: a payload (0-20 kg, walking at 1 m/s), Kp (10-40, walking at 1 m/s) "
                        "or push sweep (0-100 N lateral for 1 s, walking at 0.5 m/s), one row per value")
    p.add_argument("--terrain", choices=["plane", "rough"], default="plane",
                   help="rough: a 24 m square of the training curriculum's random rough ground (a MuJoCo heightfield)")
    p.add_argument("--roughness", type=float, default=0.05, help="rough terrain: height amplitude [m] (training: 0.02-0.08)")
    p.add_argument("--contact-threshold", type=float, default=None,
                   help="a policy on the stance odometry: the vertical foot force [N] above which a foot counts as "
                        "standing (default: the training env's, deploy.json's odometry_contact_force; "
                        f"{CONTACT_FORCE_THRESHOLD:g} N in exports that predate it)")
    p.add_argument("--csv", default=None, help="write one row per scenario (or sweep value)")
    p.add_argument("--mp4", default=None, help="render the (first) scenario offscreen to this MP4")
    p.add_argument("--viewer", action="store_true", help="show the (first) scenario in mujoco.viewer")
    return p.parse_args(argv)


def _policy_path(folder: str, name: str | None) -> str:
    if name:
        return os.path.join(folder, name)
    for candidate in ("policy.pt", "policy.onnx"):
        if os.path.isfile(os.path.join(folder, candidate)):
            return os.path.join(folder, candidate)
    raise FileNotFoundError(f"{folder!r} has no policy.pt or policy.onnx (run hfplp-export first)")


def _start(model, data, robot, spec) -> None:
    """The MJCF's 'home' keyframe if it has one, else the policy's default pose 0.35 m up."""
    import mujoco
    import numpy as np

    key = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_KEY, "home")
    if key >= 0:
        mujoco.mj_resetDataKeyframe(model, data, key)
        mujoco.mj_forward(model, data)
    else:
        mujoco.mj_resetData(model, data)
        robot.set_state(data, [0.0, 0.0, 0.35], [1.0, 0.0, 0.0, 0.0], np.asarray(spec.default_joint_pos))


def push_trials(args: argparse.Namespace) -> list[argparse.Namespace]:
    """The push scenario's trials: ``args`` itself for ``--push-trials 1``, else a copy per start and side
    (``args.push`` from the left, then from the right, at each start)."""
    import copy

    if args.push_trials == 1:
        return [args]
    trials = []
    for k in range(args.push_trials):
        for side in (1.0, -1.0):
            a = copy.copy(args)
            a.push, a.push_at = side * abs(args.push), round(args.push_at + k * PUSH_TRIAL_STEP_S, 6)
            trials.append(a)
    return trials


def run_sweep(args: argparse.Namespace, sweep: str, spec, policy) -> list[dict]:
    """One row per value of ``sweep`` (:data:`SWEEPS`) and, for the push, per trial
    (:func:`push_trials`), each a fresh scenario run."""
    import copy

    scenario, values = SWEEPS[sweep]
    rows = []
    for value in values:
        a = copy.copy(args)
        setattr(a, sweep, value)  # --payload, --kp or --push
        for trial in push_trials(a) if scenario == "push" else [a]:
            rows.append({"sweep": sweep, "value": value, **run_scenario(trial, scenario, spec, policy)})
    return rows


def _controller(args: argparse.Namespace, spec, policy):
    """The deploy loop of the exported folder: a stage-1 policy, or a DAAC policy on its base (``base/``)."""
    from hfplp_newton.deploy import ODOMETRY_INPUT, DeployController, DeploySpec, load_exported_policy

    if spec.extra_inputs in ([], [ODOMETRY_INPUT]):  # a stage-1 policy; the loop computes the stance odometry
        return DeployController(spec, policy, pd_fraction=args.pd_fraction)
    base_dir = os.path.join(args.exported, "base")
    if not os.path.isfile(os.path.join(base_dir, "deploy.json")):
        raise FileNotFoundError(f"{args.exported!r} holds a DAAC policy but no base/deploy.json (export it again)")
    base_spec = DeploySpec.load(os.path.join(base_dir, "deploy.json"))
    return DeployController(base_spec, load_exported_policy(_policy_path(base_dir, None)), compensation=(spec, policy),
                            pd_fraction=args.pd_fraction)


def run_scenario(args: argparse.Namespace, scenario: str, spec, policy, frames=None) -> dict:
    """One scenario in a fresh MuJoCo model; returns its row (tracking error, falls, torque-limit share)."""
    import mujoco
    import numpy as np

    from hfplp_newton.sim2sim import MujocoRobot, load_mjcf_with_ground, rollout, rough_patch

    terrain = rough_patch(args.roughness) if args.terrain == "rough" else None
    model = load_mjcf_with_ground(args.mjcf or DEFAULT_MJCF, terrain=terrain)
    data = mujoco.MjData(model)
    threshold = spec.odometry_contact_force if args.contact_threshold is None else args.contact_threshold
    robot = MujocoRobot(model, spec.joint_names, threshold)
    controller = _controller(args, spec, policy)
    if args.kp is not None:  # a Kp mismatch: the robot's gains differ from training's (the paper's Fig. 7)
        import dataclasses

        controller.spec = dataclasses.replace(controller.spec, kp=args.kp)
    command = {"stand": (0.0, 0.0, 0.0), "push": (0.5, 0.0, 0.0)}.get(scenario, tuple(args.command))
    if scenario == "payload":
        model.body_mass[robot.base_body] += args.payload
    _start(model, data, robot, spec)
    if terrain is not None:  # stand on the ground under the start, a little above the bumps
        data.qpos[robot.base_qadr + 2] += float(terrain.heights.max()) + 0.02
        mujoco.mj_forward(model, data)

    def on_step(d, t):
        if scenario == "push":
            d.xfrc_applied[robot.base_body, 1] = args.push if args.push_at <= t < args.push_at + PUSH_S else 0.0
        if frames is not None:
            frames(d, t)

    ground = None if terrain is None else (lambda x, y: float(terrain.height_at(np.array([x]), np.array([y]))[0]))
    tr = rollout(model, data, robot, controller, args.seconds, lambda t: command, on_step=on_step, ground_height=ground)
    keep = (tr.time >= SETTLE_S) & ((tr.time < tr.fell_at) if tr.fell else True)
    err = np.linalg.norm(tr.command[keep, :2] - tr.base_lin_vel[keep, :2], axis=1)
    odometry_error = ""
    if tr.odometry is not None:  # the estimate against the base velocity, on the steps of the tracking error
        off = np.linalg.norm(tr.odometry[keep, :2] - tr.base_lin_vel[keep, :2], axis=1)
        odometry_error = round(float(off.mean()), 4) if off.size else float("nan")
    return {
        "scenario": scenario, "terrain": args.terrain,
        "command_x": command[0], "command_y": command[1], "command_yaw": command[2],
        "vel_tracking_error_mps": round(float(err.mean()), 4) if err.size else float("nan"),
        "fell": int(tr.fell), "fell_at_s": round(float(tr.fell_at), 2) if tr.fell else "",
        "torque_limit_share": round(tr.torque_limit_share, 5),
        "distance_m": round(float(np.linalg.norm(tr.base_pos[-1, :2] - tr.base_pos[0, :2])), 3),
        "push_n": args.push if scenario == "push" else 0.0, "push_at_s": args.push_at if scenario == "push" else "",
        "odometry_error_mps": odometry_error,  # a policy on the stance odometry: |estimate - truth| in xy, as err
        "kp": controller.spec.kp, "pd_fraction": controller.pd_fraction,
    }  # fmt: skip


class _Mp4:
    """Offscreen frames of MuJoCo's renderer at 50 fps, written atomically with imageio."""

    def __init__(self, path: str, model):
        import mujoco

        try:
            import imageio.v2 as imageio
        except ImportError as err:
            raise RuntimeError("--mp4 needs imageio and imageio-ffmpeg (pip install -e .[video])") from err
        try:
            self.renderer = mujoco.Renderer(model, height=480, width=640)
        except Exception as err:  # no GL context
            raise RuntimeError(f"--mp4: MuJoCo cannot render here ({err}); set MUJOCO_GL=egl (GPU) or osmesa (CPU)") from err
        self.path = os.path.abspath(path)
        self.tmp = self.path + ".tmp.mp4"
        self.writer = imageio.get_writer(self.tmp, fps=50)
        self.camera = mujoco.MjvCamera()
        self.camera.distance, self.camera.elevation, self.camera.azimuth = 1.6, -20.0, 120.0
        self.options = mujoco.MjvOption()
        self.options.geomgroup[:] = 1  # the Menagerie Go2 shipped here has collision geoms only (group 3)

    def __call__(self, data, t) -> None:
        self.camera.lookat[:] = data.qpos[:3]
        self.renderer.update_scene(data, self.camera, scene_option=self.options)
        self.writer.append_data(self.renderer.render())

    def close(self) -> None:
        self.writer.close()
        self.renderer.close()
        os.replace(self.tmp, self.path)


def main(argv: list[str] | None = None) -> int:
    args = parse_args(argv)
    try:
        from hfplp_newton.deploy import DeploySpec, load_exported_policy

        spec_path = os.path.join(args.exported, "deploy.json")
        if not os.path.isfile(spec_path):
            raise FileNotFoundError(f"{spec_path!r} not found: give the folder hfplp-export wrote")
        if args.seconds <= SETTLE_S:
            raise ValueError(f"--seconds must be above the {SETTLE_S} s start-up, got {args.seconds}")
        if not 1 <= args.push_trials <= MAX_PUSH_TRIALS:
            raise ValueError(f"--push-trials must be 1..{MAX_PUSH_TRIALS}, got {args.push_trials}")
        if not 0.0 < args.pd_fraction <= 1.0:
            raise ValueError(f"--pd-fraction must be in (0, 1], got {args.pd_fraction}")
        if args.contact_threshold is not None and not args.contact_threshold > 0.0:
            raise ValueError(f"--contact-threshold must be a force above 0 N, got {args.contact_threshold}")
        last_push = args.push_at + (args.push_trials - 1) * PUSH_TRIAL_STEP_S
        pushed = args.sweep == "push" or bool({"push", "all"} & set(args.scenario))
        if pushed and not (SETTLE_S <= args.push_at and last_push < args.seconds):
            raise ValueError(f"--push-at must start every push after the {SETTLE_S} s start-up and before --seconds "
                             f"({args.seconds} s), got {args.push_at} (last start {last_push:g} s)")
        if args.mjcf and not os.path.isfile(args.mjcf):
            raise FileNotFoundError(f"--mjcf {args.mjcf!r} not found")
        spec = DeploySpec.load(spec_path)
        policy = load_exported_policy(_policy_path(args.exported, args.policy))
        scenarios = list(SCENARIOS) if "all" in args.scenario else args.scenario
        rows = []
        if args.sweep:
            scenarios = []
            rows = run_sweep(args, args.sweep, spec, policy)
            for r in rows:
                at = f" ({r['push_n']:+g} N at {r['push_at_s']:g} s)" if args.sweep == "push" and args.push_trials > 1 else ""
                print(f"[hfplp-sim2sim] {args.sweep} {r['value']:6.1f}{at}: error {r['vel_tracking_error_mps']:.3f} m/s, "
                      f"{'FELL' if r['fell'] else 'no fall'}, torque at limit {100 * r['torque_limit_share']:.2f} %", flush=True)
        for k, scenario in enumerate(scenarios):
            for j, trial in enumerate(push_trials(args) if scenario == "push" else [args]):
                frames = _recorder(args) if k == 0 and j == 0 and (args.mp4 or args.viewer) else None
                rows.append(run_scenario(trial, scenario, spec, policy, frames))
                if frames is not None and hasattr(frames, "close"):
                    frames.close()
                r = rows[-1]
                what = f"{scenario} {trial.push:+g} N at {trial.push_at:g} s" if scenario == "push" else scenario
                print(f"[hfplp-sim2sim] {what:8s} error {r['vel_tracking_error_mps']:.3f} m/s, "
                      f"{'FELL at ' + str(r['fell_at_s']) + ' s' if r['fell'] else 'no fall'}, "
                      f"torque at limit {100 * r['torque_limit_share']:.2f} % of joint-substeps, {r['distance_m']:.2f} m"
                      + (f", odometry off by {r['odometry_error_mps']:.3f} m/s" if r["odometry_error_mps"] != "" else ""),
                      flush=True)
        if args.csv:
            from hfplp_newton.evaluation.common import save_csv

            save_csv(args.csv, rows)
            print(f"[hfplp-sim2sim] wrote {args.csv}")
        if args.mp4:
            print(f"[hfplp-sim2sim] wrote {args.mp4}")
    except (FileNotFoundError, ValueError, RuntimeError) as err:
        print(f"hfplp-sim2sim: error: {err}", file=sys.stderr)
        return 2
    return 0


def _recorder(args: argparse.Namespace):
    """A per-step frame callback: the MP4 writer, or a passive viewer synced each step."""
    if args.mp4:
        return _LazyMp4(args.mp4)
    return _LazyViewer()


class _LazyMp4:
    """Opens the renderer on the first frame, when the scenario's model exists."""

    def __init__(self, path: str):
        self.path, self.mp4 = path, None

    def __call__(self, data, t) -> None:
        if self.mp4 is None:
            self.mp4 = _Mp4(self.path, data.model)
        self.mp4(data, t)

    def close(self) -> None:
        if self.mp4 is not None:
            self.mp4.close()


class _LazyViewer:
    def __init__(self):
        self.viewer = None

    def __call__(self, data, t) -> None:
        import time

        import mujoco.viewer

        if self.viewer is None:
            self.viewer = mujoco.viewer.launch_passive(data.model, data)
        self.viewer.sync()
        time.sleep(0.02)

    def close(self) -> None:
        if self.viewer is not None:
            self.viewer.close()


if __name__ == "__main__":
    sys.exit(main())
