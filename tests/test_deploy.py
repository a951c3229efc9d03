"""The deploy loop (numpy, no Newton) against the training env, and its pieces on their own."""

from __future__ import annotations

import json
import os

import numpy as np
import pytest
import torch

CHECKPOINTS = os.path.join(os.path.dirname(__file__), "..", "checkpoints")
NO_NOISE = "env.observations.noise={base_ang_vel=0.0, projected_gravity=0.0, joint_pos=0.0, joint_vel=0.0, joint_torque=0.0}"


# The two simulators differ by float rounding (float32 MuJoCo-Warp and torch against float64 MuJoCo and
# numpy): 1e-7 at the first step, growing about tenfold per second of walking, faster with DAAC on top.
@pytest.mark.parametrize("name, steps", [("hfplp_rough_dist", 100), ("dreamwaq_rough_dist", 100), ("hfplp_daac", 50),
                                         ("dreamwaq_rough_dist:train.actor.velocity_input=odometry", 100),
                                         ("hfplp_rough_dist:env.actuator.pd_fraction=0.25", 100),
                                         ("hfplp_rough_dist+odometry", 100), ("hfplp_rough", 100),
                                         ("hfplp_rough_split_loop", 100),
                                         ("hfplp_rough_split_loop:env.observations.odometry_fade_in_s=1.0", 100)])
def test_deploy_loop_on_newtons_compiled_model_reproduces_the_env(name, steps, tmp_path):
    """Exported policy + deploy loop in CPU MuJoCo on the MjModel Newton compiled, against LocomotionEnv
    (noise-free observations, nominal robot) at v_x = 1 m/s: the same path within 1e-5 m and the same
    observations within 1e-3 over 2 s (1 s for DAAC on its base). ``:KEY=VALUE``: the run with one setting changed.
    ``velocity_input=odometry``: the DreamWaQ policy reading the stance legs' odometry instead of CENet's velocity,
    which the loop computes from MuJoCo's foot contacts and the exported legs (``hfplp_newton.leg_kinematics``), the
    env from Newton's bodies (``mdp.odometry``). ``pd_fraction``: the motors get a quarter of the PD error, the rest
    in tau_ff, split by the exported spec in the loop and by the actuator in the env; both sims then run the motors
    at 1.5 times the trained Kp, where the split changes the torque (at the trained Kp it does not). ``+odometry``: the
    HFPLP policy given the stance odometry after its history (``train.obs_groups.actor = ["policy", "odometry"]``), its
    three new input columns set to small random weights so that the velocity the loop computes steers it.
    ``hfplp_rough``: tau_ff zeroed at the stance torques, which the export and the env must compute alike (until
    2026-12-25 each on its own randomized world 0: 0.96 N·m apart). ``hfplp_rough_split_loop``: the split HFPLP with a
    speed loop of gain 1 through that odometry in its weights, where the estimate steers the policy as the command
    does; with ``odometry_fade_in_s=1.0`` the estimate it reads fades in from the command over the first second,
    the env by each env's time since its reset and the loop by its own since its start."""
    import dataclasses

    import mujoco
    from tensordict import TensorDict

    from hfplp_newton.deploy import DeployController, DeploySpec, load_exported_policy
    from hfplp_newton.evaluation.rollout import nominal_overrides
    from hfplp_newton.rl.policy import load_policy, load_run_config
    from hfplp_newton.sim2sim import MujocoRobot, rollout
    from hfplp_newton.tasks import make_env
    from hfplp_newton.tools.export import export

    name, _, setting = name.partition(":")
    name, odometry, _ = name.partition("+odometry")
    checkpoint = os.path.join(CHECKPOINTS, name)
    if odometry:
        checkpoint = _with_odometry_input(checkpoint, str(tmp_path / "run"))
    if setting:
        key, _, value = setting.partition("=")
        checkpoint = _with_setting(checkpoint, str(tmp_path / "run"), key, json.loads(value) if value[0].isdigit() else value)
    export(checkpoint, str(tmp_path), ["jit"])
    spec = DeploySpec.load(str(tmp_path / "deploy.json"))
    policy_file = load_exported_policy(str(tmp_path / "policy.pt"))
    if spec.extra_inputs == ["base_action"]:  # DAAC: its compensation on top of the frozen base, exported in base/
        base_spec = DeploySpec.load(str(tmp_path / "base" / "deploy.json"))
        controller = DeployController(base_spec, load_exported_policy(str(tmp_path / "base" / "policy.pt")),
                                      compensation=(spec, policy_file))
    else:
        controller = DeployController(spec, policy_file)

    overrides = [*nominal_overrides(1, 0), NO_NOISE, "env.robot.init_yaw=[0.0, 0.0]", "env.robot.init_base_vel=0.0",
                 "env.robot.init_joint_pos_scale=[1.0, 1.0]"]
    cfg, path = load_run_config(checkpoint, overrides, "cpu")
    env = make_env(cfg, "cpu")
    policy, _ = load_policy(cfg, path, env, "cpu")
    if "pd_fraction" in setting:  # a gain error in both sims: the split's torque then differs from the plain law's
        env.sim.actuator.kp_nominal.mul_(1.5)
        controller.spec = dataclasses.replace(controller.spec, kp=1.5 * spec.kp)
    env.commands_manager.set_fixed(torch.tensor([1.0, 0.0, 0.0]))
    obs = env.reset()
    env_obs, env_pos = [], []
    with torch.inference_mode():
        for _ in range(steps):
            obs, _, _, _ = env.step(policy(TensorDict(dict(obs), batch_size=[1])))
            env_obs.append(obs["proprio"][0].numpy().copy())
            env_pos.append(env.base_pos[0].numpy().copy())

    model = env.sim.solver.mj_model
    data = mujoco.MjData(model)
    robot = MujocoRobot(model, spec.joint_names)
    env.reset()  # the state the env's rollout started from (a nominal reset is deterministic)
    q0 = env.sim.joint_q[0].numpy()
    robot.set_state(data, q0[:3], [q0[6], q0[3], q0[4], q0[5]], env.joint_pos[0].numpy())  # Newton's quaternion is xyzw
    trace = rollout(model, data, robot, controller, steps * spec.policy_dt, lambda t: (1.0, 0.0, 0.0))

    assert not trace.fell
    assert trace.base_pos[-1, 0] > 0.25 * steps * spec.policy_dt  # it walks
    np.testing.assert_allclose(trace.base_pos, np.asarray(env_pos), rtol=0.0, atol=1e-5)
    np.testing.assert_allclose(trace.observations, np.asarray(env_obs), rtol=0.0, atol=1e-3)


def _with_setting(run: str, out: str, key: str, value) -> str:
    """A copy of ``run`` (config and checkpoints) in ``out`` whose config ``key`` (dotted, e.g. ``train.actor.x``) is
    ``value``."""
    import shutil

    shutil.copytree(run, out, ignore=shutil.ignore_patterns("progress.csv", "exported"))
    with open(os.path.join(out, "config.json")) as f:
        cfg = json.load(f)
    *path, last = key.split(".")
    section = cfg
    for part in path:
        section = section[part]
    section[last] = value
    with open(os.path.join(out, "config.json"), "w") as f:
        json.dump(cfg, f)
    return out


def _with_odometry_input(run: str, out: str) -> str:
    """A copy of ``run`` in ``out`` whose actor reads the stance odometry after the history (``add_odometry_input``),
    with the odometry's columns at N(0, 0.02^2) weights (seeded) instead of zero."""
    from hfplp_newton.io import atomic_torch_save
    from hfplp_newton.rl.policy import load_run_config
    from hfplp_newton.rl.reparam import add_odometry_input
    from hfplp_newton.rl.runner import load_checkpoint

    cfg, ckpt = load_run_config(run)
    data = add_odometry_input(cfg, load_checkpoint(ckpt, "cpu"))
    weight = data["actor_state_dict"]["mlp.0.weight"]
    weight[:, -3:] = 0.02 * torch.randn(weight.shape[0], 3, generator=torch.Generator().manual_seed(0))
    _with_setting(run, out, "train.obs_groups.actor", ["policy", "odometry"])
    atomic_torch_save(data, os.path.join(out, os.path.basename(ckpt)))
    return out


def _spec(**changes):
    from hfplp_newton.deploy import DeploySpec

    data = dict(joint_names=["a", "b"], default_joint_pos=[0.1, -0.2], torque_limits=[5.0, 10.0], mode="hybrid",
                kp=20.0, kd=0.5, position_scale=0.25, torque_scale=2.0, tau_offset=[1.0, -1.0], clip_actions=100.0,
                obs_terms=["projected_gravity", "joint_pos", "joint_torque", "last_action"],
                obs_scales={"joint_torque": 0.05}, obs_clip=100.0, history_length=3, policy_dt=0.02, physics_dt=0.005)
    data.update(changes)
    return DeploySpec(**data)


def test_controller_maps_actions_and_evaluates_the_hybrid_law():
    from hfplp_newton.deploy import DeployController

    spec = _spec()
    seen = []
    controller = DeployController(spec, lambda x: (seen.append(x.copy()), np.array([[1.0, -2.0, 0.5, 4.0]]))[1])
    flat = controller.observe([0.0, 0.0, 0.0], [0.0, 0.0, -1.0], [0.0, 0.0, 0.0], [0.1, -0.2], [0.0, 0.0])
    assert flat.shape == (3 * (3 + 2 + 2 + 4),) and np.allclose(flat.reshape(3, -1), flat[:11])  # a fresh history repeats o_0
    a = controller.act()
    assert seen[0].dtype == np.float32 and seen[0].shape == (1, 33)
    np.testing.assert_allclose(controller.q_ref, [0.1 + 0.25, -0.2 - 0.5])
    np.testing.assert_allclose(controller.tau_ff, [1.0 + 1.0, -1.0 + 8.0])
    tau = controller.torque([0.1, -0.2], [6.0, 0.0])
    np.testing.assert_allclose(tau, [2.0 + 20.0 * 0.25 - 0.5 * 6.0, 7.0 - 20.0 * 0.5])  # within the limits
    assert controller.torque([1.0, 1.0], [0.0, -100.0]).tolist() == [-5.0, 10.0]  # clamped to the motor limits
    obs = controller.observe([0.0] * 3, [0.0, 0.0, -1.0], [0.0] * 3, [0.1, -0.2], [0.0, 0.0]).reshape(3, -1)[-1]
    np.testing.assert_allclose(obs[-4:], a)  # the last action
    np.testing.assert_allclose(obs[5:7], [-5.0 * 0.05, 10.0 * 0.05])  # the last substep's torque, scaled


@pytest.mark.parametrize("mode", ["hybrid", "position"])
def test_a_pd_fraction_keeps_every_substeps_torque_at_the_trained_gain_and_alpha_of_a_gain_change(mode):
    import dataclasses

    from hfplp_newton.deploy import DeployController

    actions = np.array([[1.0, -2.0, 0.5, 4.0]]) if mode == "hybrid" else np.array([[1.0, -2.0]])
    spec = _spec(mode=mode, torque_limits=[100.0, 100.0])  # no clamp: the law alone
    plain, shifted = (DeployController(spec, lambda x: actions, pd_fraction=f) for f in (1.0, 0.25))
    q = [0.05, -0.3]
    for c in (plain, shifted):
        for _ in range(2):  # a second step: the shift starts from the policy's torque again, it does not pile up
            c.observe([0.0] * 3, [0.0, 0.0, -1.0], [0.0] * 3, q, [0.0, 0.0])
            a = c.act()
    np.testing.assert_allclose(shifted.q_ref - q, 0.25 * (plain.q_ref - q))
    np.testing.assert_allclose(a, actions[0])  # the policy's own action: what its next observation holds
    for q_now, qd in (([0.05, -0.3], [0.0, 0.0]), ([0.1, -0.25], [1.0, -2.0])):
        np.testing.assert_allclose(shifted.torque(q_now, qd), plain.torque(q_now, qd))
    trained = plain.torque(q, [0.0, 0.0])
    for c in (plain, shifted):  # the motors' gain differs from the trained 20 (Fig. 7): the loop keeps assuming 20
        c.spec = dataclasses.replace(c.spec, kp=40.0)
    moved = [c.torque(q, [0.0, 0.0]) - trained for c in (plain, shifted)]
    np.testing.assert_allclose(moved[0], 20.0 * (plain.q_ref - q))
    np.testing.assert_allclose(moved[1], 0.25 * moved[0])
    with pytest.raises(ValueError, match="pd_fraction must be in \\(0, 1\\], got 0.0"):
        DeployController(spec, lambda x: actions, pd_fraction=0.0)
    # a policy trained with env.actuator.pd_fraction: its spec's split composes with the loop's own
    trained_split = DeployController(dataclasses.replace(spec, pd_fraction=0.5), lambda x: actions, pd_fraction=0.5)
    trained_split.observe([0.0] * 3, [0.0, 0.0, -1.0], [0.0] * 3, q, [0.0, 0.0])
    trained_split.act()
    np.testing.assert_allclose(trained_split.q_ref, shifted.q_ref)
    np.testing.assert_allclose(trained_split.tau_ff, shifted.tau_ff)
    with pytest.raises(ValueError, match="deploy spec: pd_fraction must be in \\(0, 1\\], got 2.0"):
        DeployController(dataclasses.replace(spec, pd_fraction=2.0), lambda x: actions)


def test_gravity_in_base_of_a_tilted_body():
    from hfplp_newton.deploy import gravity_in_base

    np.testing.assert_allclose(gravity_in_base([1.0, 0.0, 0.0, 0.0]), [0.0, 0.0, -1.0], atol=1e-12)
    half = np.pi / 4  # rolled +90 degrees about x: the body's y axis points up, so gravity is along -y
    np.testing.assert_allclose(gravity_in_base([np.cos(half), np.sin(half), 0.0, 0.0]), [0.0, -1.0, 0.0], atol=1e-12)


def test_spec_round_trips_and_refuses_unmeasurable_terms(tmp_path):
    from hfplp_newton.deploy import DeployController, DeploySpec

    path = _spec().save(str(tmp_path / "deploy.json"))
    assert DeploySpec.load(path) == _spec()
    data = json.loads(open(path).read())
    data["obs_terms"].append("base_lin_vel")
    (tmp_path / "bad.json").write_text(json.dumps(data))
    with pytest.raises(ValueError, match="base_lin_vel"):
        DeploySpec.load(str(tmp_path / "bad.json"))
    with pytest.raises(ValueError, match="DAAC"):
        DeployController(_spec(extra_inputs=["base_action"]), lambda x: x)
    with pytest.raises(ValueError, match="not a DAAC policy"):
        DeployController(_spec(), lambda x: x, compensation=(_spec(), lambda x: x))


def test_sim2sim_counts_the_torque_limit_only_until_the_fall():
    """A robot that has fallen thrashes against its limits: the share, like the env's, stops at the fall."""
    import mujoco

    from hfplp_newton.deploy import DeployController
    from hfplp_newton.sim2sim import MujocoRobot, load_mjcf_with_ground, rollout

    legs = [f"{leg}_{joint}_joint" for leg in ("FL", "FR", "RL", "RR") for joint in ("hip", "thigh", "calf")]
    spec = _spec(joint_names=legs, default_joint_pos=[0.0, 0.9, -1.8] * 4, torque_limits=[23.7, 23.7, 45.43] * 4,
                 tau_offset=[0.0] * 12, obs_terms=["projected_gravity"], history_length=1)
    calls = []

    def policy(x):  # at rest for its first step, then full feed-forward torque on every joint
        calls.append(1)
        return np.zeros((1, 24)) if len(calls) == 1 else np.concatenate([np.zeros((1, 12)), np.full((1, 12), 50.0)], 1)

    model = load_mjcf_with_ground(os.path.join(os.path.dirname(__file__), "..", "scenes", "go2_mjcf", "go2.xml"))
    data = mujoco.MjData(model)
    robot = MujocoRobot(model, legs)
    robot.set_state(data, [0.0, 0.0, 0.5], [0.0, 1.0, 0.0, 0.0], spec.default_joint_pos)  # upside down: fallen at once
    trace = rollout(model, data, robot, DeployController(spec, policy), 1.0, lambda t: (0.0, 0.0, 0.0))
    assert trace.fell and trace.fell_at == pytest.approx(spec.policy_dt)
    assert len(calls) == 50 and trace.torque_limit_share == 0.0  # 49 steps at the limit, all after the fall


def test_sim2sim_cli_runs_every_scenario_on_the_shipped_mjcf(tiny_hfplp_run, tmp_path, capsys):
    import csv

    from hfplp_newton.tools.export import export
    from hfplp_newton.tools.sim2sim import SCENARIOS, main

    out = tmp_path / "exported"
    export(tiny_hfplp_run, str(out), ["jit"])
    table = tmp_path / "s2s.csv"
    assert main([str(out), "--scenario", "all", "--seconds", "1.5", "--push-at", "1.0", "--csv", str(table)]) == 0
    rows = list(csv.DictReader(table.open()))
    assert [r["scenario"] for r in rows] == list(SCENARIOS)
    for r in rows:
        assert 0.0 <= float(r["torque_limit_share"]) <= 1.0 and r["fell"] in ("0", "1")
    assert "stand" in capsys.readouterr().out
    sweep = tmp_path / "kp.csv"
    assert main([str(out), "--sweep", "kp", "--seconds", "1.5", "--csv", str(sweep)]) == 0
    values = [float(r["value"]) for r in csv.DictReader(sweep.open())]
    assert values == [10.0, 15.0, 20.0, 25.0, 30.0, 40.0]
    assert [float(r["kp"]) for r in csv.DictReader(sweep.open())] == values  # the motors' gain of each row
    assert main([str(out), "--pd-fraction", "1.5"]) == 2
    assert "--pd-fraction must be in (0, 1], got 1.5" in capsys.readouterr().err
    assert main([str(tmp_path / "nothing")]) == 2
    assert "deploy.json" in capsys.readouterr().err
    assert main([str(out), "--mjcf", str(tmp_path / "missing.xml")]) == 2
    assert main([str(out), "--scenario", "push", "--seconds", "1.5"]) == 2  # the default push at 3 s would never come
    assert "--push-at must start every push after the 1.0 s start-up and before --seconds (1.5 s), got 3.0" in capsys.readouterr().err
    assert main([str(out), "--scenario", "push", "--seconds", "3.2", "--push-trials", "4"]) == 2  # the last at 3.3 s
    assert "got 3.0 (last start 3.3 s)" in capsys.readouterr().err
    pushes = tmp_path / "push.csv"
    assert main([str(out), "--scenario", "push", "--seconds", "1.5", "--push-at", "1.0", "--push-trials", "2", "--push", "30",
                 "--csv", str(pushes)]) == 0
    trials = [(float(r["push_n"]), float(r["push_at_s"])) for r in csv.DictReader(pushes.open())]
    assert trials == [(30.0, 1.0), (-30.0, 1.0), (30.0, 1.1), (-30.0, 1.1)]  # both sides at each start


def test_rough_patch_heightfield_matches_the_generated_terrain():
    """MuJoCo's heightfield stands where hfplp_newton.terrain put the ground (at the grid's vertices)."""
    import mujoco

    from hfplp_newton.sim2sim import load_mjcf_with_ground, rough_patch
    from hfplp_newton.tools.sim2sim import DEFAULT_MJCF

    terrain = rough_patch(0.05, size=4.0)
    model = load_mjcf_with_ground(DEFAULT_MJCF, terrain=terrain)
    data = mujoco.MjData(model)
    mujoco.mj_forward(model, data)
    ground = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_GEOM, "sim2sim_terrain")
    rng = np.random.default_rng(0)
    for ix, iy in rng.integers(5, terrain.heights.shape[0] - 5, size=(8, 2)):
        x, y = terrain.origin[0] + ix * terrain.cell_size, terrain.origin[1] + iy * terrain.cell_size
        hit = np.zeros(1, dtype=np.int32)
        # a ray straight down onto the terrain geom alone (geomgroup None, flg_static 1, bodyexclude -1)
        dist = mujoco.mj_ray(model, data, np.array([x, y, 2.0]), np.array([0.0, 0.0, -1.0]), None, 1, -1, hit)
        assert hit[0] == ground
        assert 2.0 - dist == pytest.approx(float(terrain.heights[ix, iy]), abs=2e-3)
    assert terrain.heights.std() > 0.01  # rough, not flat


def test_the_deploy_loop_imports_neither_newton_nor_warp_nor_torch():
    """What goes to a robot: hfplp_newton.deploy and hfplp_newton.sim2sim run on numpy and MuJoCo."""
    import subprocess
    import sys

    code = ("import sys, hfplp_newton.deploy, hfplp_newton.sim2sim; "
            "print(sorted(m for m in ('warp', 'newton', 'torch') if m in sys.modules))")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True).stdout
    assert out.strip() == "[]"


def test_a_policy_that_reads_the_stance_odometry_gets_it_after_the_history_and_needs_the_contacts():
    from hfplp_newton.deploy import ODOMETRY_INPUT, DeployController
    from hfplp_newton.leg_kinematics import stance_velocity

    # two one-joint legs: a hinge about y at the base origin, its foot 0.3 m below (radius 0)
    legs = [{"columns": [k], "parent_frames": [[0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 1.0]],
             "child_frames": [[0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 1.0]], "axes": [[0.0, 1.0, 0.0]], "foot": f"F{k}",
             "foot_offset": [0.0, 0.0, -0.3], "foot_radius": 0.0} for k in range(2)]
    seen = []
    controller = DeployController(_spec(extra_inputs=[ODOMETRY_INPUT], legs=legs), lambda x: seen.append(x) or np.zeros((1, 4)))
    args = ([0.0, 0.0, 0.0], [0.0, 0.0, -1.0], [0.0, 0.0, 0.0], [0.1, -0.2], [2.0, 0.0])
    with pytest.raises(ValueError, match="foot contact"):
        controller.observe(*args)
    history = controller.observe(*args, foot_contact=[True, False])
    controller.act()
    # leg 0 swings its foot back at 2 rad/s x 0.3 m: the base moves forward at 0.6 m/s over that stance foot
    np.testing.assert_allclose(controller.velocity, [0.3 * 2.0 * np.cos(0.1), 0.0, -0.3 * 2.0 * np.sin(0.1)], atol=1e-12)
    np.testing.assert_allclose(controller.velocity, stance_velocity(legs, *args[3:], args[0], args[1], [1, 0]))
    np.testing.assert_allclose(seen[0][0], np.concatenate([history, controller.velocity]).astype(np.float32))
    with pytest.raises(ValueError, match="no legs"):
        DeployController(_spec(extra_inputs=[ODOMETRY_INPUT]), lambda x: np.zeros((1, 4)))


def test_mujoco_foot_contacts_are_the_planted_feet():
    import mujoco

    from hfplp_newton.sim2sim import MujocoRobot, load_mjcf_with_ground
    from hfplp_newton.tools.sim2sim import DEFAULT_MJCF

    model = load_mjcf_with_ground(DEFAULT_MJCF)
    data = mujoco.MjData(model)
    mujoco.mj_resetDataKeyframe(model, data, 0)  # "home": standing on its four feet
    mujoco.mj_forward(model, data)
    robot = MujocoRobot(model, [f"{leg}_{j}_joint" for leg in ("FL", "FR", "RL", "RR") for j in ("hip", "thigh", "calf")])
    assert robot.foot_contact(data, ["FL", "FR", "RL", "RR"]).all()
    data.qpos[2] += 0.2  # lifted clear of the ground
    mujoco.mj_forward(model, data)
    assert not robot.foot_contact(data, ["FL", "FR", "RL", "RR"]).any()
    with pytest.raises(ValueError, match="'paw'"):
        robot.foot_contact(data, ["paw"])


def test_sim2sim_reports_how_far_the_stance_odometry_is_from_the_truth(tmp_path, capsys):
    import csv

    from hfplp_newton.tools.export import export
    from hfplp_newton.tools.sim2sim import main

    out = tmp_path / "exported"
    export(os.path.join(CHECKPOINTS, "dreamwaq_rough_odometry"), str(out), ["jit"])
    rows = {}
    for threshold in ("1", "20"):
        table = tmp_path / f"walk_{threshold}.csv"
        assert main([str(out), "--scenario", "walk", "stand", "--seconds", "3", "--contact-threshold", threshold,
                     "--csv", str(table)]) == 0
        rows[threshold] = {r["scenario"]: r for r in csv.DictReader(table.open())}
    err = {t: float(r["walk"]["odometry_error_mps"]) for t, r in rows.items()}
    # a standing robot's estimate is exact; walking on the MJCF's soft contacts, feet that touch the ground with a
    # few newtons while they still swing make the estimate err, and a foot-force threshold of 20 N keeps them out
    assert float(rows["1"]["stand"]["odometry_error_mps"]) < 0.02
    assert err["20"] < 0.75 * err["1"], err
    # without --contact-threshold the loop takes the training env's (deploy.json's; 1 N in older exports)
    spec = json.loads((out / "deploy.json").read_text())
    assert spec["odometry_contact_force"] == 1.0
    (out / "deploy.json").write_text(json.dumps({**spec, "odometry_contact_force": 20.0}))
    table = tmp_path / "walk_spec.csv"
    assert main([str(out), "--scenario", "walk", "--seconds", "3", "--csv", str(table)]) == 0
    assert float(next(csv.DictReader(table.open()))["odometry_error_mps"]) == err["20"]
    del spec["odometry_contact_force"]
    (out / "deploy.json").write_text(json.dumps(spec))
    from hfplp_newton.deploy import DeploySpec

    assert DeploySpec.load(str(out / "deploy.json")).odometry_contact_force == 1.0
    assert main([str(out), "--contact-threshold", "0"]) == 2
    assert "--contact-threshold must be a force above 0 N, got 0.0" in capsys.readouterr().err


def test_a_policy_reads_the_stance_odometry_by_its_velocity_input_or_after_the_history_and_in_no_other_way():
    from hfplp_newton.config import load_task
    from hfplp_newton.deploy import reads_stance_odometry

    hfplp, dreamwaq = load_task("hfplp"), load_task("dreamwaq")
    assert not reads_stance_odometry(hfplp) and not reads_stance_odometry(dreamwaq)
    hfplp.train.obs_groups["actor"] = ["policy", "odometry"]
    assert reads_stance_odometry(hfplp)
    dreamwaq.train.actor["velocity_input"] = "odometry"
    assert reads_stance_odometry(dreamwaq)
    hfplp.train.obs_groups["actor"] = ["odometry", "policy"]  # the export would take the velocity first
    with pytest.raises(ValueError, match=r"train.obs_groups.actor = \['odometry', 'policy'\]"):
        reads_stance_odometry(hfplp)
    dreamwaq.train.obs_groups["actor"] = ["policy", "odometry"]
    with pytest.raises(ValueError, match="read the odometry twice"):
        reads_stance_odometry(dreamwaq)


def test_the_deploy_spec_refuses_an_odometry_averaged_over_frames():
    """The deploy loop computes one frame's stance odometry: a policy set to read it averaged over frames
    (``env.observations.odometry_frames``) would meet another input on the robot, so its spec is refused by name."""
    from hfplp_newton.deploy import spec_from_config
    from hfplp_newton.rl.policy import load_run_config

    run = os.path.join(CHECKPOINTS, "hfplp_rough_split_nominal_loop")
    cfg, _ = load_run_config(run, ["env.observations.odometry_frames=5"])
    with pytest.raises(ValueError, match="odometry_frames = 5"):
        spec_from_config(cfg, ["j"] * 12, [0.0] * 12, [1.0] * 12, [0.0] * 12, legs=[{}])
    cfg, _ = load_run_config(run)
    assert spec_from_config(cfg, ["j"] * 12, [0.0] * 12, [1.0] * 12, [0.0] * 12, legs=[{}]).extra_inputs == ["stance_odometry"]


def test_the_deploy_spec_carries_the_odometrys_fade_in_and_the_loop_refuses_a_negative_one():
    """``env.observations.odometry_fade_in_s`` goes into the spec of a policy that reads the stance odometry (0 for one
    that does not: it has no odometry to fade), and the loop refuses a negative fade by name."""
    import dataclasses

    from hfplp_newton.deploy import DeployController, spec_from_config
    from hfplp_newton.rl.policy import load_run_config

    joints = (["j"] * 12, [0.0] * 12, [1.0] * 12, [0.0] * 12)
    cfg, _ = load_run_config(os.path.join(CHECKPOINTS, "hfplp_rough_split_nominal_loop"), ["env.observations.odometry_fade_in_s=1.5"])
    spec = spec_from_config(cfg, *joints, legs=[{}])
    assert spec.odometry_fade_in_s == 1.5
    plain, _ = load_run_config(os.path.join(CHECKPOINTS, "hfplp_rough_split"), ["env.observations.odometry_fade_in_s=1.5"])
    assert spec_from_config(plain, *joints).odometry_fade_in_s == 0.0
    with pytest.raises(ValueError, match="odometry_fade_in_s must be a finite number of seconds >= 0, got -0.5"):
        DeployController(dataclasses.replace(spec, odometry_fade_in_s=-0.5), lambda x: x)

