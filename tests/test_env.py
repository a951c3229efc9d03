"""Environment semantics: observation layout, zero-copy views, resets, determinism, standing."""

import numpy as np
import pytest
import torch

from .conftest import HostTraffic, make_env


def _only_weights(**weights: float) -> str:
    """An ``env.rewards.weights`` override that charges only ``weights``: every other term at 0."""
    from hfplp_newton.config import RewardCfg

    return "{" + ", ".join(f"{k} = {weights.get(k, 0.0)}" for k in RewardCfg().weights) + "}"


def test_observation_shapes(plane_env):
    env = plane_env
    obs = env.get_observations()
    n = env.num_envs
    assert obs["proprio"].shape == (n, 69)  # [w 3, g 3, cmd 3, q 12, qd 12, tau 12, a 24]
    assert obs["policy"].shape == (n, 345)  # H = 5
    scan = len(env.height_scan_values[0])
    assert obs["critic"].shape == (n, 69 + 3 + scan + 4 + 4 + 3)
    assert obs["labels"].shape == (n, 3 + 3 + 12 + 3)  # a_b, w_dot_b, F_c (4 x 3), F_ext
    assert obs["estimator"].shape == (n, 3)


def test_observation_layout_names_the_columns_of_one_step(plane_env):
    from hfplp_newton.config import ConfigError

    env = plane_env
    env.reset()
    a = torch.linspace(-0.5, 0.5, env.num_actions).repeat(env.num_envs, 1)
    obs, *_ = env.step(a)
    layout = env.observation_layout("policy")
    assert [(name, width) for name, _, width in layout][-1] == ("last_action", 24)
    assert all(s1 == s0 + w0 for (_, s0, w0), (_, s1, _) in zip(layout, layout[1:])) and layout[0][1] == 0
    assert layout[-1][1] + layout[-1][2] == obs["proprio"].shape[1]
    _, start, width = layout[-1]
    torch.testing.assert_close(obs["proprio"][:, start : start + width], a * env.cfg.observations.scales.get("last_action", 1.0))
    assert sum(w for *_, w in env.observation_layout("privileged")) == obs["critic"].shape[1] - obs["proprio"].shape[1]
    with pytest.raises(ConfigError, match="'labels'"):
        env.observation_layout("labels")


def test_history_is_a_sliding_window(plane_env):
    env = plane_env
    env.reset()
    before = env.obs["policy"].view(env.num_envs, 5, 69).clone()
    env.step(torch.zeros(env.num_envs, env.num_actions))
    after = env.obs["policy"].view(env.num_envs, 5, 69)
    live = ~env.reset_buf
    torch.testing.assert_close(after[live, :-1], before[live, 1:])


def test_state_tensors_are_views_of_warp_arrays(plane_env):
    sim = plane_env.sim
    pairs = [
        (sim.joint_q, sim.state.joint_q),
        (sim.joint_qd, sim.state.joint_qd),
        (sim.body_q, sim.state.body_q),
        (sim.body_qd, sim.state.body_qd),
        (sim.actuator.q_ref, sim.actuator.wp_q_ref),
        (sim.actuator.tau_applied, sim.actuator.wp_tau_applied),
        (sim.disturbance.force_ext, sim.disturbance.wp_force_ext),
        (sim.contact_force, sim.contact_sensor.total_force),
    ]
    for tensor, array in pairs:
        assert tensor.data_ptr() == array.ptr
    # a write through the tensor is seen by Warp, without a copy
    old = float(sim.actuator.wp_kp.numpy()[0, 0])
    sim.actuator.kp[0, 0] = 42.0
    assert float(sim.actuator.wp_kp.numpy()[0, 0]) == 42.0
    sim.actuator.kp[0, 0] = old


def test_reset_subset_changes_only_those_envs():
    env = make_env(4)
    for _ in range(5):
        env.step(0.3 * torch.ones(env.num_envs, env.num_actions))
    q_before = env.sim.joint_q.clone()
    len_before = env.episode_length_buf.clone()
    env.reset_envs(torch.tensor([1, 3]))
    q_after = env.sim.joint_q
    torch.testing.assert_close(q_after[[0, 2]], q_before[[0, 2]], rtol=0, atol=0)
    assert not torch.allclose(q_after[[1, 3]], q_before[[1, 3]])
    assert env.episode_length_buf[[1, 3]].eq(0).all()
    assert env.episode_length_buf[[0, 2]].equal(len_before[[0, 2]])
    # the reset envs start at their spawn height with a fresh history
    torch.testing.assert_close(env.base_pos[[1, 3], 2], torch.full((2,), env.cfg.robot.init_height), atol=1e-5, rtol=0)
    hist = env.obs["policy"].view(4, 5, -1)
    torch.testing.assert_close(hist[[1, 3], 0], hist[[1, 3], -1])


def _rollout(seed: int) -> torch.Tensor:
    env = make_env(2, overrides=[f"env.seed={seed}", "env.disturbance.enabled=true"])
    gen = torch.Generator().manual_seed(0)
    out = []
    for _ in range(20):
        obs, _, _, _ = env.step(torch.randn(2, env.num_actions, generator=gen))
        out.append(obs["critic"].clone())
    return torch.stack(out)


def test_fixed_seed_gives_identical_rollouts():
    a, b = _rollout(7), _rollout(7)
    torch.testing.assert_close(a, b, rtol=0, atol=0)
    assert not torch.equal(a, _rollout(8))


def test_default_pose_stands_for_two_seconds():
    # zero actions are the PD law on the default pose with tau_ff at 0 N·m; with the stance torques (the tasks'
    # zero of tau_ff) added, a zero-action robot started from a randomized reset can sink into a split
    env = make_env(2, overrides=["env.disturbance.enabled=false", 'env.actuator.feedforward_offset="none"'])
    steps = int(2.0 / env.dt)
    for _ in range(steps):
        _, _, done, _ = env.step(torch.zeros(env.num_envs, env.num_actions))
        assert not done.any(), "a robot holding its default pose fell"
    assert (env.base_pos[:, 2] > 0.2).all()
    assert (env.projected_gravity[:, 2] < -0.95).all()  # upright
    assert env.foot_contact.all()
    # the feet carry the weight
    weight = env.sim.body_mass.sum(dim=1) * 9.81
    torch.testing.assert_close(env.sim.foot_contact_force[..., 2].sum(dim=1), weight, rtol=0.05, atol=0.0)


def test_termination_penalty_is_added_after_the_clip():
    import math

    weights = _only_weights(tracking_lin_vel=1.0, feet_air_time=1.0, termination=-10.0)
    env = make_env(2, overrides=[f"env.rewards.weights={weights}"])
    q = env.sim.joint_q.clone()
    q[0, 3:7] = torch.tensor([1.0, 0.0, 0.0, 0.0])  # env 0 upside down: it terminates on the next step
    env.sim.write_state(torch.ones(2, dtype=torch.bool), q, torch.zeros_like(env.sim.joint_qd))
    _, reward, done, extras = env.step(torch.zeros(2, env.num_actions))
    assert done.tolist() == [True, False] and not extras["time_outs"].any()
    dt = env.dt
    assert -10.0 * dt <= reward[0].item() <= -10.0 * dt + 1.0 * dt + 1e-6  # clip(tracking, 0) - 10 dt
    assert 0.0 <= reward[1].item() <= 1.0 * dt + 1e-6 and not math.isnan(reward[1].item())


def test_per_env_nominal_gains_survive_resets():
    """A Kp sweep sets per-env nominal gains; resets re-randomize around them (here with factor 1)."""
    env = make_env(3, overrides=["env.domain_rand.kp_factor=[1.0, 1.0]"])
    act = env.sim.actuator
    act.kp_nominal[:] = torch.tensor([[10.0], [20.0], [40.0]])
    env.reset()
    torch.testing.assert_close(act.kp[:, 0], torch.tensor([10.0, 20.0, 40.0]))
    assert act.kp.data_ptr() == act.wp_kp.ptr  # what the actuator kernel reads


def test_air_time_pays_the_swing_once_at_touchdown():
    import torch

    from hfplp_newton.mdp.rewards import advance_air_time

    dt, k = 0.02, 7
    # one foot: stance, k steps of swing, touch-down, stance
    contacts = [True] + [False] * k + [True, True]
    air = torch.zeros(1, 1)
    last = torch.ones(1, 1, dtype=torch.bool)
    touchdowns, swings = [], []
    for c in contacts:
        air, touchdown, swing = advance_air_time(air, last, torch.tensor([[c]]), dt)
        last = torch.tensor([[c]])
        touchdowns.append(bool(touchdown))
        swings.append(float(swing))
    assert touchdowns == [False] * (k + 1) + [True, False]
    assert abs(swings[k + 1] - k * dt) < 1e-6  # the step off the ground is ridden out by the contact filter
    assert float(air) == 0.0


def test_feet_air_time_rewards_only_commanded_motion(plane_env):
    import torch

    from hfplp_newton.mdp.rewards import feet_air_time

    env = plane_env
    env.foot_touchdown = torch.ones_like(env.foot_touchdown)
    env.foot_swing_time = torch.full_like(env.foot_swing_time, 0.7)
    env.commands_manager.set_fixed(torch.tensor([1.0, 0.0, 0.0]))
    torch.testing.assert_close(feet_air_time(env, 0.5), torch.full((env.num_envs,), 4 * 0.2))
    env.commands_manager.set_fixed(torch.tensor([0.0, 0.0, 0.5]))
    assert float(feet_air_time(env, 0.5).abs().sum()) == 0.0
    env.reset()


def test_command_curriculum_widens_after_a_well_tracked_episode():
    # stand-still commands are tracked almost perfectly by a robot that drops onto its feet
    env = make_env(2, overrides=[
        "env.terminations.episode_length_s=0.1", "env.commands.curriculum=true", "env.commands.max_curriculum=1.0",
        "env.robot.init_base_vel=0.0",
        "env.commands.lin_vel_x=[0.0, 0.0]", "env.commands.lin_vel_y=[0.0, 0.0]", "env.commands.ang_vel_yaw=[0.0, 0.0]",
    ])
    assert env.commands_manager.lin_vel_x_range == (0.0, 0.0)
    for _ in range(env.max_episode_length):
        _, _, done, extras = env.step(torch.zeros(env.num_envs, env.num_actions))
    assert bool(done.all()) and bool(extras["time_outs"].all())
    assert env.commands_manager.lin_vel_x_range == (-0.5, 0.5)
    assert float(extras["log"]["Curriculum/max_command_x"]) == 0.5


def test_terrain_curriculum_leaves_the_first_episode_after_a_start_unjudged():
    env = make_env(2, overrides=[
        "env.terrain.kind=heightfield", "env.terrain.num_rows=2", "env.terrain.num_cols=2",
        "env.terrain.curriculum=true", "env.terminations.episode_length_s=0.1",
        "env.commands.lin_vel_x=[1.0, 1.0]", "env.commands.lin_vel_y=[0.0, 0.0]",
    ])  # fmt: skip
    judged = []
    env.curriculum.update = lambda mask, distance, commanded: judged.append((mask.clone(), commanded.clone()))
    env.episode_length_buf[:] = torch.tensor([0, env.max_episode_length - 2])  # as rsl-rl's init_at_random_ep_len
    for _ in range(2 * env.max_episode_length):
        env.step(torch.zeros(env.num_envs, env.num_actions))
    # env 1's first episode, cut to 2 steps by its random start, ends first, then env 0's first, of full length:
    # neither is judged. Their second episodes are, on the full commanded distance
    masks = [m.tolist() for m, _ in judged]
    assert masks == [[False, False], [False, False], [False, True], [True, False]]
    assert float(judged[2][1][1]) == pytest.approx(1.0 * 0.1)  # 1 m/s over the 0.1-s episode


def test_terrain_curriculum_moves_the_masked_envs_up_past_half_a_sub_terrain_and_down_under_half_the_command():
    from types import SimpleNamespace

    from hfplp_newton.mdp.curriculum import TerrainCurriculum

    terrain = SimpleNamespace(centers=np.zeros((5, 1, 3)))
    curriculum = TerrainCurriculum(terrain, 8.0, 4, 0, True, "cpu", torch.Generator().manual_seed(0))
    curriculum.levels[:] = torch.tensor([2, 2, 2, 4])
    distance = torch.tensor([4.5, 3.0, 1.0, 5.0])
    commanded = torch.tensor([4.0, 6.0, 10.0, 10.0])  # env 1 walked half its command: it stays
    curriculum.update(torch.ones(4, dtype=torch.bool), distance, commanded)
    assert curriculum.levels.tolist()[:3] == [3, 2, 1]
    assert 0 <= curriculum.levels[3] < 5  # past the hardest row: back to a random one, as in legged_gym
    curriculum.update(torch.tensor([False, False, True, False]), distance, commanded)  # only masked envs move
    assert curriculum.levels.tolist()[:3] == [3, 2, 0]


def test_state_pins_copy_rebound_tensors_back_into_their_buffers():
    from types import SimpleNamespace

    from hfplp_newton.step_graph import StatePins

    state = SimpleNamespace(count=torch.zeros(3), groups={"policy": torch.zeros(2)}, name="not a tensor")
    count_buf, policy_buf = state.count, state.groups["policy"]
    pins = StatePins([state])
    state.count = state.count + 1.0  # a step rebinding its attributes, as the env's terms do
    state.groups = {"policy": torch.ones(2)}
    pins.restore()
    assert state.count is count_buf and torch.equal(count_buf, torch.ones(3))
    assert state.groups["policy"] is policy_buf and torch.equal(policy_buf, torch.ones(2))
    state.count = torch.zeros(4)
    with pytest.raises(RuntimeError, match=r"count became \(4,\)"):
        pins.restore()


def test_capturing_the_env_step_needs_cuda():
    from hfplp_newton.config import ConfigError, load_task
    from hfplp_newton.env import LocomotionEnv

    cfg = load_task("hfplp", ["env.terrain.kind=plane", "env.num_envs=2", "env.sim.capture_env_step=true"]).env
    with pytest.raises(ConfigError, match="capture_env_step .* needs a CUDA device, got 'cpu'"):
        LocomotionEnv(cfg, "cpu")


def test_the_friction_cone_and_impratio_reach_the_solver_and_bad_ones_are_named():
    import mujoco

    from hfplp_newton.config import ConfigError, load_task
    from hfplp_newton.env import LocomotionEnv

    env = make_env(1, overrides=["env.sim.cone=elliptic", "env.sim.impratio=100"])
    model = env.sim.solver.mj_model
    assert (model.opt.cone, model.opt.impratio) == (mujoco.mjtCone.mjCONE_ELLIPTIC, 100.0)
    for key, value, needle in (("cone", "soft", "env.sim.cone must be 'pyramidal' or 'elliptic', got 'soft'"),
                               ("impratio", "0.5", "env.sim.impratio must be a finite number >= 1, got 0.5"),
                               ("impratio", "nan", "env.sim.impratio must be a finite number >= 1, got nan")):
        cfg = load_task("hfplp", ["env.terrain.kind=plane", "env.num_envs=1", f"env.sim.{key}={value}"]).env
        with pytest.raises(ConfigError, match=needle):
            LocomotionEnv(cfg, "cpu")


@pytest.mark.parametrize("terrain", ["plane", "heightfield"])
def test_graphed_step_body_neither_synchronizes_nor_uploads_host_data(terrain):
    """A CUDA graph can record neither a host synchronization (``.item()``, ``int(t)``) nor a copy
    of host data (a Python list used as an index, ``torch.tensor(...)``); on the CPU both show up
    as dispatcher ops, so the graphed step body is checked here."""
    small_grid = ["env.terrain.num_rows=2", "env.terrain.num_cols=2"] if terrain == "heightfield" else []
    env = make_env(num_envs=2, overrides=["env.disturbance.enabled=true", f"env.terrain.kind={terrain}", *small_grid])
    actions = torch.zeros(env.num_envs, env.num_actions)
    env.episode_length_buf.fill_(env.max_episode_length - 1)  # every env resets: the whole body runs
    with torch.inference_mode(), HostTraffic() as traffic:
        env._step_body(actions, graphed=True)
    assert traffic.ops == []


def test_joint_tracking_on_the_mean_action_leaves_out_the_exploration_noise():
    only = _only_weights(joint_tracking=-1.0)
    rewards = {}
    for target in ("sampled", "mean"):
        env = make_env(1, overrides=[f"env.rewards.weights={only}", "env.rewards.only_positive=false",
                                     f'env.rewards.joint_tracking_target="{target}"'])
        mean = torch.zeros(1, env.num_actions)
        noisy = mean.clone()
        noisy[0, :12] = 0.8  # the sampled q_ref: 0.2 rad off the mean on every joint
        _, reward, _, _ = env.step(noisy, action_mean=mean)
        act = env.sim.actuator
        q_mean = act.default_joint_pos
        expected = {"sampled": (act.q_ref - env.joint_pos), "mean": (q_mean - env.joint_pos)}[target]
        torch.testing.assert_close(reward, -expected.square().sum(dim=1) * env.dt)
        rewards[target] = float(reward[0])
    assert rewards["mean"] != rewards["sampled"]


def test_centered_joint_tracking_is_the_mean_charge_on_average_and_rewards_a_sample_nearer_q():
    from types import SimpleNamespace

    from hfplp_newton.mdp.rewards import joint_tracking

    n, scale = 3, 0.25
    actuator = SimpleNamespace(position_target=lambda a: scale * a[:, :n], q_ref=None)  # default pose 0
    mean = torch.tensor([[0.4, -0.8, 1.2, 9.0, 9.0, 9.0]])  # the tau_ff half must not matter
    env = SimpleNamespace(sim=SimpleNamespace(actuator=actuator), action_mean=mean, joint_pos=torch.tensor([[0.0, 0.1, 0.2]]))
    eps = torch.tensor([[0.3, -0.1, 0.5]])
    charge = {}
    for sign in (1.0, -1.0):  # an antithetic pair of samples around the mean
        actuator.q_ref = scale * (mean[:, :n] + sign * eps)
        for target in ("sampled", "mean", "centered"):
            charge[target, sign] = joint_tracking(env, target)
        torch.testing.assert_close(charge["sampled", sign] - charge["centered", sign], (scale * eps).square().sum(dim=1))
    torch.testing.assert_close((charge["centered", 1.0] + charge["centered", -1.0]) / 2, charge["mean", 1.0])
    # the sample whose q_ref lies nearer q is charged less; the "mean" charge cannot tell the two apart
    nearer = 1.0 if (scale * (mean[:, :n] + eps) - env.joint_pos).square().sum() < (scale * (mean[:, :n] - eps) - env.joint_pos).square().sum() else -1.0
    assert charge["centered", nearer] < charge["centered", -nearer]
    assert torch.equal(charge["mean", 1.0], charge["mean", -1.0])


def test_action_terms_on_the_mean_action_leave_out_the_exploration_noise():
    from hfplp_newton.config import ConfigError

    for term in ("action_rate", "smoothness"):
        weight = -1.0
        weights = _only_weights(**{term: weight})
        env = make_env(1, overrides=[f"env.rewards.weights={weights}", "env.rewards.only_positive=false",
                                     'env.rewards.action_terms_target="mean"'])
        rng = torch.Generator().manual_seed(0)
        means = [torch.full((1, env.num_actions), 0.1 * k) for k in range(4)]  # a ramp of mean actions
        history = [torch.zeros(1, env.num_actions)] * 2  # the two actions before the first step: zeroed at reset
        env.reset()
        for m in means:
            noisy = m + torch.randn(m.shape, generator=rng)  # exploration noise the term must not see
            _, reward, _, _ = env.step(noisy, action_mean=m)
            a2, a1 = history[-2], history[-1]
            diff = (m - a1) if term == "action_rate" else (m - 2 * a1 + a2)
            torch.testing.assert_close(reward, weight * diff.square().sum(dim=1) * env.dt)
            history.append(m)
    with pytest.raises(ConfigError, match="action_terms_target"):
        make_env(1, overrides=['env.rewards.action_terms_target="noisy"'])
    with pytest.raises(ConfigError, match="action_terms_target.*'centered'"):  # a joint-tracking form only
        make_env(1, overrides=['env.rewards.action_terms_target="centered"'])


def test_a_pd_fraction_sends_the_motors_alpha_of_the_pd_error_with_the_same_torques():
    """env.actuator.pd_fraction = alpha: the same actions walk the same trajectory (the same torque at the nominal Kp),
    while the motors' PD error at the observed joint positions is alpha of the policy's, the rest in tau_ff, and
    joint_tracking charges that smaller error."""
    from hfplp_newton.config import ConfigError

    alpha = 0.25
    common = [f"env.rewards.weights={_only_weights(joint_tracking=-1.0)}", "env.rewards.only_positive=false",
              'env.rewards.joint_tracking_target="sampled"', "env.domain_rand.kp_factor=[1.0, 1.0]"]
    plain = make_env(1, overrides=common)
    split = make_env(1, overrides=[*common, f"env.actuator.pd_fraction={alpha}"])
    rng = torch.Generator().manual_seed(3)
    plain.reset()
    split.reset()
    kp = split.cfg.actuator.kp
    for _ in range(5):
        a = 0.5 * torch.randn(1, plain.num_actions, generator=rng)
        q_seen = split.observed_joint_pos()
        assert 0.0 < float((q_seen - split.joint_pos).abs().max()) <= split.cfg.observations.noise["joint_pos"] + 1e-6
        _, r_plain, _, _ = plain.step(a)
        _, r_split, _, _ = split.step(a)
        torch.testing.assert_close(split.joint_pos, plain.joint_pos, rtol=1e-4, atol=1e-5)  # the same torques
        p, s = plain.sim.actuator, split.sim.actuator
        torch.testing.assert_close(s.q_ref - q_seen, alpha * (p.q_ref - q_seen))
        torch.testing.assert_close(s.tau_ff, p.tau_ff + kp * (1 - alpha) * (p.q_ref - q_seen))
        torch.testing.assert_close(r_split, -(s.q_ref - split.joint_pos).square().sum(dim=1) * split.dt)
        assert float(-r_split) < 0.5 * float(-r_plain)
    for bad in (0.0, 1.5):
        with pytest.raises(ConfigError, match=f"pd_fraction must be in \\(0, 1\\], got {bad}"):
            make_env(1, overrides=[f"env.actuator.pd_fraction={bad}"])
    with pytest.raises(ConfigError, match="pd_fraction=0.5 needs mode 'hybrid'"):
        make_env(1, task="dreamwaq", overrides=["env.actuator.pd_fraction=0.5"])


def test_a_ramped_weight_charges_its_fraction_and_bad_ramps_are_refused():
    from hfplp_newton.config import ConfigError

    only = _only_weights(joint_tracking=-1.0)
    common = [f"env.rewards.weights={only}", "env.rewards.only_positive=false"]
    full = make_env(1, overrides=common)
    ramped = make_env(1, overrides=[*common, "env.rewards.ramp_steps={joint_tracking = 4}"])
    assert float(ramped.reward_ramp.scale_of("joint_tracking")) == 1.0  # full weight unless training starts it
    ramped.start_curricula()
    a = torch.full((1, full.num_actions), 0.5)
    for k in range(6):
        _, r_full, _, _ = full.step(a)
        _, r_ramp, _, _ = ramped.step(a)
        torch.testing.assert_close(r_ramp, r_full * min(k / 4, 1.0))  # the step's reward, then one step along
    for bad, needle in (("{joint_tracking = 0}", "positive integer"), ("{joint_tracking = 2.5}", "ramp_steps"),
                        ("{smoothness = 10}", "no non-zero weight")):
        with pytest.raises(ConfigError, match=needle):
            make_env(1, overrides=[*common, f"env.rewards.ramp_steps={bad}"])


def test_a_runner_passes_the_policy_mean_to_the_env():
    from hfplp_newton.rl.runner import make_runner

    from .conftest import small_env_cfg

    from hfplp_newton.env import LocomotionEnv

    # either term on the mean needs it, and so does the centered joint tracking
    for key, target in (("joint_tracking_target", "mean"), ("action_terms_target", "mean"), ("joint_tracking_target", "centered")):
        cfg = small_env_cfg(2, overrides=[f'env.rewards.{key}="{target}"', "train.num_steps_per_env=4"])
        env = LocomotionEnv(cfg.env, "cpu")
        runner = make_runner(cfg, env, "cpu", tensorboard=False, verbose=False)
        obs = runner.env.get_observations()
        sampled = runner.alg.act(obs)
        runner.env.step(sampled)
        torch.testing.assert_close(env.action_mean, runner.alg.actor.output_mean)
        assert not torch.equal(env.action_mean, env.actions)  # the noise is in the applied action only


@pytest.mark.parametrize("priority", [True, False])
def test_the_drawn_foot_friction_reaches_the_contacts_with_friction_priority(priority):
    # MuJoCo takes the larger friction of a contact's two geoms unless their priorities differ
    env = make_env(2, overrides=["env.domain_rand.friction=[0.2, 1.25]", "env.disturbance.enabled=false",
                                 f"env.domain_rand.friction_priority={str(priority).lower()}"])
    for _ in range(20):
        env.step(torch.zeros(env.num_envs, env.num_actions))
    lay = env.sim.layout
    drawn = env.sim.model.shape_material_mu.numpy()[: env.num_envs * lay.shape_stride].reshape(env.num_envs, -1)[:, 0]
    assert drawn.min() < 0.9 < 1.0 < drawn.max(), "the seed should draw one friction on each side of the terrain's"
    data = env.sim.solver.mjw_data
    count = int(data.nacon.numpy()[0])
    world = data.contact.worldid.numpy()[:count]
    friction = data.contact.friction.numpy()[:count, 0]
    assert count > 0 and set(world.tolist()) == {0, 1}
    for w in (0, 1):
        expected = drawn[w] if priority else max(drawn[w], env.cfg.terrain.friction)
        np.testing.assert_allclose(friction[world == w], expected, rtol=1e-6)


def test_joint_damping_friction_and_armature_are_randomized_per_world():
    env = make_env(3, overrides=["env.domain_rand.joint_damping=[0.5, 2.5]", "env.domain_rand.joint_friction=[0.0, 0.3]",
                                 "env.domain_rand.armature_factor=[0.5, 2.0]"])
    mjw = env.sim.solver.mjw_model
    lay = env.sim.layout
    joints = slice(lay.dof_offset, lay.dof_offset + len(lay.joint_names))
    damping = mjw.dof_damping.numpy()[:, joints]
    assert damping.shape == (3, 12) and (damping >= 0.5).all() and (damping <= 2.5).all()
    assert len({tuple(row) for row in damping.round(6)}) == 3  # each world its own
    friction = mjw.dof_frictionloss.numpy()[:, joints]
    assert (friction >= 0.0).all() and (friction <= 0.3).all() and friction.std() > 0.0
    armature = mjw.dof_armature.numpy()[:, joints]
    assert (armature >= 0.005 - 1e-7).all() and (armature <= 0.02 + 1e-7).all()
    assert (mjw.dof_damping.numpy()[:, : lay.dof_offset] == 0.0).all()  # the free base is not damped

    # the simulation uses them: with the gains off, damped joints fold more slowly under gravity
    def folding_speed(rand):
        e = make_env(1, overrides=[f"env.domain_rand.joint_damping=[{rand}, {rand}]", "env.actuator.kp=0.0",
                                   "env.actuator.kd=0.0", "env.domain_rand.joint_friction=[0.0, 0.0]"])
        for _ in range(5):
            e.step(torch.zeros(1, e.num_actions))
        return float(e.joint_vel.abs().mean())

    assert folding_speed(3.0) < 0.7 * folding_speed(0.0)


@pytest.mark.parametrize("on", [True, False])
def test_the_graphed_step_hands_its_log_count_to_the_logger_without_reading_it(on):
    """``log_counts_in_extras`` (set when the per-rollout episode log trains): the replayed step returns every log with
    its device-side episode count and reads nothing back; off, it reads the count to drop an empty log itself. The
    recorded graph is stood in for: on the CPU the env step is never captured."""
    env = make_env(num_envs=2)
    env.log_counts_in_extras = on
    n = env.num_envs
    out = ({"policy": torch.zeros(n, 3)}, torch.ones(n), torch.zeros(n, dtype=torch.bool), torch.zeros(n, dtype=torch.bool),
           {"Metrics/fall_rate": torch.tensor(0.5)}, torch.tensor(0))
    env._step_graph = type("Replay", (), {"replay": lambda self, actions: out})()
    env._step_graph_key = (env.sim.disturbance.active, env.commands_manager.fixed is None, env.step_hook)
    with HostTraffic() as traffic:
        _, _, _, extras = env._replay_step(torch.zeros(n, env.num_actions))
    if on:
        assert traffic.ops == [] and int(extras["log_counts"]) == 0 and "Metrics/fall_rate" in extras["log"]
    else:
        assert traffic.ops == ["_local_scalar_dense"] and extras["log"] == {} and "log_counts" not in extras
