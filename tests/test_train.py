"""Stage-1 training through rsl-rl: a few PPO iterations per task, checkpoints, reloading, CLI errors."""

import os

import pytest
import torch

from hfplp_newton.config import load_task
from hfplp_newton.rl.logging import read_progress
from hfplp_newton.tools.train import main as train_main
from hfplp_newton.tools.train import parse_args, train

from .conftest import TINY_TRAIN as TINY
from .conftest import assert_one_error_line


def _policy_actions(runner, obs):
    policy = runner.get_inference_policy(device="cpu")
    with torch.no_grad():
        return policy(obs)


@pytest.mark.parametrize("task", ["hfplp", "dreamwaq"])
def test_two_iterations_checkpoint_and_reload(task, tmp_path):
    from hfplp_newton.env import LocomotionEnv
    from hfplp_newton.rl.runner import find_checkpoint, make_runner

    args = parse_args(["--task", task, "--logdir", str(tmp_path), *TINY])
    summary, runner = train(args)
    ckpt = find_checkpoint(summary["run_dir"])
    assert os.path.basename(ckpt) == "model_1.pt" and summary["iterations"] == 2
    # where the iterations' time went: rollout against PPO update, from progress.csv
    assert summary["collection_s_per_it"] > 0.0 and summary["learning_s_per_it"] > 0.0
    assert summary["collection_share"] == pytest.approx(
        summary["collection_s_per_it"] / (summary["collection_s_per_it"] + summary["learning_s_per_it"]))
    assert os.path.isfile(os.path.join(summary["run_dir"], "config.json"))
    assert os.path.isfile(os.path.join(summary["run_dir"], "progress.csv"))
    obs = runner.env.get_observations()
    expected = _policy_actions(runner, obs)
    assert expected.shape == (4, 24 if task == "hfplp" else 12)

    cfg = load_task(task, ["env.terrain.kind=plane"])
    cfg.env.num_envs = 4
    fresh = make_runner(cfg, LocomotionEnv(cfg.env, "cpu"), "cpu")
    fresh.load(ckpt, map_location="cpu")
    torch.testing.assert_close(_policy_actions(fresh, obs), expected, rtol=0, atol=0)


def test_the_same_seed_gives_the_same_run(tmp_path):
    """Initial weights, action noise and minibatch order all follow --seed: a run can be rerun exactly."""

    def weights(name, seed):
        summary, runner = train(parse_args(["--task", "hfplp", "--logdir", str(tmp_path / name), "--seed", seed, *TINY]))
        rows = read_progress(os.path.join(summary["run_dir"], "progress.csv"))
        return runner.alg.actor.state_dict(), [(r["learning_rate"], r["action_std"]) for r in rows]

    (first, curve_first), (again, curve_again), (other, _) = weights("a", "3"), weights("b", "3"), weights("c", "4")
    assert curve_first == curve_again
    for key in first:
        torch.testing.assert_close(again[key], first[key], rtol=0, atol=0)
    assert any(not torch.equal(other[key], first[key]) for key in first)


def test_a_resumed_segment_repeats_too(tmp_path):
    """Resuming the same checkpoint twice gives the same weights: a run split across calls can be rerun."""
    import shutil

    summary, _ = train(parse_args(["--task", "hfplp", "--logdir", str(tmp_path / "run"), "--seed", "5", *TINY]))
    copy = shutil.copytree(summary["run_dir"], tmp_path / "copy")
    weights = []
    for run in (summary["run_dir"], str(copy)):
        _, runner = train(parse_args(["--resume", run, *TINY, "--max-iterations", "3"]))
        weights.append(runner.alg.actor.state_dict())
    for key in weights[0]:
        torch.testing.assert_close(weights[1][key], weights[0][key], rtol=0, atol=0)


def test_resume_continues_the_run(tmp_path):
    summary, _ = train(parse_args(["--task", "hfplp", "--logdir", str(tmp_path), *TINY]))
    resumed, runner = train(parse_args(["--resume", summary["run_dir"], *TINY, "--max-iterations", "3"]))
    assert resumed["run_dir"] == summary["run_dir"]
    assert resumed["iterations"] == 3 and resumed["iterations_this_call"] == 1
    assert os.path.basename(resumed["checkpoint"]) == "model_2.pt"
    # the resumed episodes end spread out, as in a fresh run, not all together (only falls end early)
    env = runner.env.env
    assert int(env.episode_length_buf.max()) > 8 and len(set(env.episode_length_buf.tolist())) > 1
    # whose finished episodes are then tails for one episode length: those rows are marked
    rows = read_progress(os.path.join(summary["run_dir"], "progress.csv"))
    assert [r["partial_episodes"] for r in rows] == [0.0, 0.0, 1.0]


def test_checkpoint_keeps_the_curricula_and_resume_restores_them(tmp_path):
    from hfplp_newton.env import LocomotionEnv
    from hfplp_newton.rl.runner import make_runner

    grid = ["env.terrain.kind=heightfield", "env.terrain.num_rows=3", "env.terrain.num_cols=2", "env.terrain.size=4.0",
            "env.terrain.border=1.0", "env.commands.curriculum=true"]  # fmt: skip

    def runner_on(num_envs):
        cfg = load_task("hfplp", grid)
        cfg.env.num_envs = num_envs
        return make_runner(cfg, LocomotionEnv(cfg.env, "cpu"), "cpu")

    trained = runner_on(4)
    env = trained.env.env
    env.curriculum.levels.copy_(torch.tensor([2, 0, 1, 2]))
    env.commands_manager._ranges[0] = torch.tensor([-1.5, 2.0])
    ckpt = str(tmp_path / "model_7.pt")
    trained.save(ckpt)

    resumed = runner_on(4)
    fresh = resumed.env.env
    assert fresh.curriculum.levels.tolist() != [2, 0, 1, 2]  # drawn anew (seeded) at build
    resumed.load(ckpt, map_location="cpu")
    assert fresh.curriculum.levels.tolist() == [2, 0, 1, 2]
    assert fresh.commands_manager.lin_vel_x_range == (-1.5, 2.0)
    # every env was reset onto its restored level: spawned near that sub-terrain's centre
    torch.testing.assert_close(fresh.env_origins, fresh.curriculum.origins())
    offset = (fresh.base_pos[:, :2] - fresh.env_origins[:, :2]).abs().max()
    assert offset <= fresh.cfg.robot.init_xy_offset + 1e-5

    small = runner_on(3)
    with pytest.raises(ValueError, match=r"model_7.pt: cannot restore the curricula: terrain levels saved for \(4,\) envs"):
        small.load(ckpt, map_location="cpu")
    # playing or evaluating loads the actor only: the env keeps its own size and curricula
    levels = small.env.env.curriculum.levels.clone()
    small.load(ckpt, load_cfg={"actor": True}, map_location="cpu")
    assert torch.equal(small.env.env.curriculum.levels, levels)


def test_a_resume_its_checkpoint_refuses_leaves_the_run_config_as_it_was(tmp_path):
    """Another env count than the run's cannot take its terrain levels: the resume fails at the checkpoint's load, and
    the run's config.json keeps the run's own env count, so the run can still be resumed as it was trained."""
    grid = ["--set", "env.terrain.kind=heightfield", "--set", "env.terrain.num_rows=3", "--set", "env.terrain.num_cols=2",
            "--set", "env.terrain.size=4.0", "--set", "env.terrain.border=1.0"]  # fmt: skip
    summary, _ = train(parse_args(["--task", "hfplp", "--logdir", str(tmp_path), *TINY, *grid, "--max-iterations", "1"]))
    config = os.path.join(summary["run_dir"], "config.json")
    with open(config, "rb") as f:
        before = f.read()
    again = ["--resume", summary["run_dir"], "--device", "cpu", "--no-tensorboard", "--max-iterations", "2"]
    with pytest.raises(ValueError, match=r"cannot restore the curricula: terrain levels saved for \(4,\) envs"):
        train(parse_args([*again, "--set", "env.num_envs=2"]))
    with open(config, "rb") as f:
        assert f.read() == before
    resumed, _ = train(parse_args(again))
    assert resumed["iterations"] == 2


def test_force_curriculum_advances_with_training_and_resumes(tmp_path):
    from hfplp_newton.rl.logging import read_progress
    from hfplp_newton.rl.runner import find_checkpoint, load_checkpoint

    ramp = ["--set", "env.disturbance.enabled=true", "--set", "env.disturbance.curriculum_steps=100"]
    summary, runner = train(parse_args(["--task", "hfplp", "--logdir", str(tmp_path), *TINY, *ramp]))
    steps = 2 * 8  # iterations x train.num_steps_per_env
    scale = runner.env.env.sim.disturbance.force_scale
    assert float(scale[0]) == pytest.approx(steps / 100, abs=1e-5)
    saved = load_checkpoint(find_checkpoint(summary["run_dir"]), "cpu")["infos"]["env_state"]["disturbance"]
    assert float(saved["force_scale"][0]) == pytest.approx(steps / 100, abs=1e-5)
    # logged with the other episode statistics, on the steps where episodes end (none may in 16 steps)
    assert "disturbance_scale" in read_progress(os.path.join(summary["run_dir"], "progress.csv"))[0]

    resumed, runner = train(parse_args(["--resume", summary["run_dir"], *TINY, "--max-iterations", "3"]))
    assert float(runner.env.env.sim.disturbance.force_scale[0]) == pytest.approx((steps + 8) / 100, abs=1e-5)


def test_reward_ramp_grows_the_weight_from_zero_with_training_and_resumes(tmp_path):
    from hfplp_newton.rl.runner import find_checkpoint, load_checkpoint

    ramp = ["--set", "env.rewards.weights.joint_tracking=-0.2", "--set", "env.rewards.ramp_steps={joint_tracking = 40}"]
    summary, runner = train(parse_args(["--task", "hfplp", "--logdir", str(tmp_path), *TINY, *ramp]))
    steps = 2 * 8  # iterations x train.num_steps_per_env
    assert float(runner.env.env.reward_ramp.scale_of("joint_tracking")) == pytest.approx(steps / 40, abs=1e-5)
    saved = load_checkpoint(find_checkpoint(summary["run_dir"]), "cpu")["infos"]["env_state"]["rewards"]
    assert saved["names"] == ["joint_tracking"] and float(saved["scale"][0]) == pytest.approx(steps / 40, abs=1e-5)
    _, runner = train(parse_args(["--resume", summary["run_dir"], *TINY, "--max-iterations", "6"]))
    assert float(runner.env.env.reward_ramp.scale_of("joint_tracking")) == 1.0  # 48 steps: reached and held


def test_slim_checkpoint_acts_the_same_and_cannot_resume(tiny_hfplp_run, tmp_path, capsys):
    import json
    import shutil

    from hfplp_newton.env import LocomotionEnv
    from hfplp_newton.rl.policy import load_policy, load_run_config
    from hfplp_newton.rl.runner import find_checkpoint, load_checkpoint, slim_checkpoint

    full = find_checkpoint(tiny_hfplp_run)
    run = tmp_path / "slim_run"
    run.mkdir()
    shutil.copyfile(os.path.join(tiny_hfplp_run, "config.json"), run / "config.json")
    slim = slim_checkpoint(full, str(run / "model_1.pt"))
    assert "optimizer_state_dict" not in load_checkpoint(slim, "cpu")
    assert os.path.getsize(slim) < 0.5 * os.path.getsize(full)
    cfg, _ = load_run_config(str(run), ["env.num_envs=2"])
    env = LocomotionEnv(cfg.env, "cpu")
    obs = env.get_observations()
    with torch.no_grad():
        a_full = load_policy(cfg, full, env, "cpu")[0](obs)
        a_slim = load_policy(cfg, slim, env, "cpu")[0](obs)
    torch.testing.assert_close(a_slim, a_full, rtol=0, atol=0)
    assert train_main(["--resume", str(run), *TINY]) == 2
    assert "slim checkpoint" in capsys.readouterr().err
    with open(run / "config.json") as f:
        assert json.load(f)["env"]["num_envs"] != 2  # a failed resume leaves the run's files alone


def test_cenet_loss_decreases_on_a_fixed_batch():
    from hfplp_newton.rl.models import CENet

    torch.manual_seed(0)
    net = CENet(history_dim=225, obs_dim=45)
    history = torch.randn(256, 225)
    velocity = history[:, -45:-42] * 0.5  # a learnable target
    next_obs = history[:, -45:] * 0.9
    opt = torch.optim.Adam(net.parameters(), lr=1e-3)
    losses = []
    for _ in range(200):
        loss = net.loss(history, velocity, next_obs)["total"]
        opt.zero_grad()
        loss.backward()
        opt.step()
        losses.append(loss.item())
    assert losses[-1] < 0.5 * losses[0]


@pytest.mark.parametrize("detach", [False, True])
def test_cenet_reconstruction_reaches_the_velocity_estimate_only_when_not_detached(detach):
    from hfplp_newton.rl.models import CENet

    torch.manual_seed(0)
    net = CENet(history_dim=225, obs_dim=45, detach_velocity=detach)
    history = torch.randn(64, 225)
    losses = net.loss(history, torch.randn(64, 3), torch.randn(64, 45))
    losses["reconstruction"].backward()
    last = [m for m in net.encoder.modules() if isinstance(m, torch.nn.Linear)][-1]
    code = 3 + net.latent_dim
    velocity_rows = last.weight.grad[[0, 1, 2, code, code + 1, code + 2]]  # the velocity's mean and log-variance
    latent_rows = last.weight.grad[3:code]
    assert latent_rows.abs().sum() > 0
    assert (velocity_rows.abs().sum() == 0) == detach


@pytest.mark.parametrize(
    "argv, message",
    [
        (["--task", "walk"], "unknown task 'walk'"),
        (["--set", "env.rewards.weigths={a=1}"], "unknown config key 'env.rewards.weigths'"),
        (["--set", "train.algorithm.clip=0.1"], "unknown config key 'train.algorithm.clip'"),
        (["--set", "train.torch_compile_mode=reduce-overhead"], "got 'reduce-overhead'"),
        (["--fine-tune", "no/such/model.pt"], "checkpoint not found: 'no/such/model.pt'"),
        (["--resume", "no/such/run"], "checkpoint not found: 'no/such/run'"),
    ],
)
def test_cli_errors_are_one_clear_line(argv, message, capsys):
    assert train_main(["--device", "cpu", *argv]) == 2
    assert_one_error_line(capsys, "hfplp-train", message)


@pytest.mark.parametrize("task", ["dreamwaq", "hfplp_daac"])
def test_ppo_update_starts_from_the_policy_that_acted(task, tiny_hfplp_run):
    """The auxiliary network (CENet, DO) feeds the policy, so it may only change after PPO's update:
    PPO's first mini-batch must see the rollout's own action distribution (KL = 0)."""
    from hfplp_newton.rl.runner import make_runner
    from hfplp_newton.tasks import make_env

    overrides = ["env.terrain.kind=plane", "env.num_envs=4", "train.num_steps_per_env=8"]
    cfg = load_task(task, overrides)
    if task == "hfplp_daac":
        from hfplp_newton.rl.runner import find_checkpoint

        cfg.daac.base_checkpoint = find_checkpoint(tiny_hfplp_run)
    runner = make_runner(cfg, make_env(cfg, "cpu"), "cpu", verbose=False)
    alg = runner.alg
    obs = runner.env.get_observations()
    with torch.inference_mode():
        for _ in range(cfg.train.num_steps_per_env):
            obs, rewards, dones, extras = runner.env.step(alg.act(obs))
            alg.process_env_step(obs, rewards, dones, extras)
    alg.compute_returns(obs)
    kls = []
    measure = alg.actor.get_kl_divergence

    def recording(old, new):
        kl = measure(old, new)
        kls.append(float(kl.mean()))
        return kl

    alg.actor.get_kl_divergence = recording
    alg.update()
    assert kls[0] == pytest.approx(0.0, abs=1e-10)
    assert max(kls) > 0.0  # later mini-batches see the updated policy


def test_interrupt_saves_the_last_finished_iteration(tmp_path, monkeypatch):
    from hfplp_newton.env import LocomotionEnv
    from hfplp_newton.rl.runner import list_checkpoints

    real_step, calls = LocomotionEnv.step, [0]

    def step(self, actions, **kwargs):
        calls[0] += 1
        if calls[0] == 2 * 8 + 3:  # inside the third iteration's rollout
            raise KeyboardInterrupt
        return real_step(self, actions, **kwargs)

    monkeypatch.setattr(LocomotionEnv, "step", step)
    args = [*TINY, "--max-iterations", "3", "--set", "train.save_interval=100", "--logdir", str(tmp_path)]
    summary, _ = train(parse_args(["--task", "hfplp", *args]))
    assert [it for it, _ in list_checkpoints(summary["run_dir"])] == [0, 1]
    monkeypatch.setattr(LocomotionEnv, "step", real_step)
    resumed, _ = train(parse_args(["--resume", summary["run_dir"], *TINY, "--max-iterations", "3"]))
    assert resumed["iterations_this_call"] == 1 and os.path.basename(resumed["checkpoint"]) == "model_2.pt"


def test_fine_tune_refuses_a_checkpoint_of_another_action_mapping(tiny_hfplp_run, capsys):
    # (another tau_ff scale is the same policy rescaled, tests/test_reparam.py; another q_ref scale is not)
    argv = ["--device", "cpu", "--task", "hfplp_ft", "--fine-tune", tiny_hfplp_run, "--set", "env.actuator.position_scale=0.5"]
    assert train_main(argv) == 2
    err = capsys.readouterr().err
    assert "env.actuator.position_scale = 0.25 but this task has 0.5" in err and "--set env.actuator.position_scale=0.25" in err


@pytest.mark.parametrize("task", ["hfplp", "dreamwaq"])
def test_a_fine_tune_from_an_actor_only_checkpoint_warms_a_fresh_critic_with_the_actor_held(task, tmp_path, capsys):
    import shutil

    from hfplp_newton.rl.runner import find_checkpoint, list_checkpoints, load_checkpoint, slim_checkpoint

    base, _ = train(parse_args(["--task", task, "--logdir", str(tmp_path / "base"), *TINY]))
    folder = tmp_path / "actor_only"
    folder.mkdir()
    shutil.copy(os.path.join(base["run_dir"], "config.json"), folder)
    actor_only = slim_checkpoint(find_checkpoint(base["run_dir"]), str(folder / "model_1.pt"), keep_critic=False)
    argv = ["--task", task, "--fine-tune", actor_only, *TINY, "--logdir", str(tmp_path / "ft")]
    assert train_main(argv) == 2
    err = capsys.readouterr().err
    assert "has no critic" in err and "train.critic_warmup_iterations" in err
    summary, runner = train(parse_args([*argv, "--max-iterations", "3", "--set", "train.critic_warmup_iterations=2"]))
    start = load_checkpoint(actor_only, "cpu")["actor_state_dict"]
    held = load_checkpoint(dict(list_checkpoints(summary["run_dir"]))[1], "cpu")["actor_state_dict"]
    policy_keys = [k for k in start if not k.startswith("estimator.")]
    for key in policy_keys:  # the two held updates leave the actor (and its std) as loaded
        torch.testing.assert_close(held[key], start[key], rtol=0, atol=0)
    learned = runner.alg.actor.state_dict()
    assert any(not torch.equal(learned[k], start[k]) for k in policy_keys)  # the third moves it
    if task == "dreamwaq":  # CENet learns from its own loss while the actor is held
        assert any(not torch.equal(held[k], start[k]) for k in start if k.startswith("estimator."))
    assert runner.alg.learning_rate <= 1.5e-3  # the held updates' zero KL did not raise it


def test_checkpoints_only_at_save_interval_and_the_end(tmp_path):
    from hfplp_newton.rl.runner import list_checkpoints

    args = [*TINY, "--max-iterations", "6", "--set", "train.save_interval=2", "--logdir", str(tmp_path)]
    summary, _ = train(parse_args(["--task", "dreamwaq", *args]))
    assert [it for it, _ in list_checkpoints(summary["run_dir"])] == [0, 2, 4, 5]


@pytest.mark.parametrize("task", ["hfplp", "dreamwaq"])
def test_fused_optimizer_trains_the_same_run_and_resumes(task, tmp_path):
    """train.fused_optimizer swaps PPO's (and CENet's) Adam for fused Adam: the same update to rounding."""

    def run(name, *extra):
        summary, runner = train(parse_args(["--task", task, "--logdir", str(tmp_path / name), "--seed", "5", *TINY, *extra]))
        return summary, runner

    plain, plain_runner = run("plain")
    fused, fused_runner = run("fused", "--set", "train.fused_optimizer=true")
    optimizers = [fused_runner.alg.optimizer] + ([fused_runner.alg.auxiliary_optimizer] if task == "dreamwaq" else [])
    assert all(o.defaults["fused"] and all(g["fused"] for g in o.param_groups) for o in optimizers)
    assert not plain_runner.alg.optimizer.defaults.get("fused")
    for key, value in plain_runner.alg.actor.state_dict().items():
        torch.testing.assert_close(fused_runner.alg.actor.state_dict()[key], value, rtol=1e-4, atol=1e-5)
    resumed, runner = train(parse_args(["--resume", fused["run_dir"], *TINY, "--max-iterations", "3"]))
    assert resumed["iterations"] == 3 and runner.alg.optimizer.defaults["fused"]
    assert runner.alg.optimizer.state_dict()["state"], "the resumed run kept Adam's moments"


def test_fused_optimizer_needs_adam(tmp_path):
    from hfplp_newton.config import ConfigError

    with pytest.raises(ConfigError, match="fused_optimizer needs Adam"):
        train(parse_args(["--task", "hfplp", "--logdir", str(tmp_path), *TINY, "--set", "train.fused_optimizer=true",
                          "--set", 'train.algorithm.optimizer="sgd"']))


def test_a_chunk_ends_on_the_save_interval_and_the_last_one_at_the_max_minutes_deadline():
    from hfplp_newton.tools.train import chunk_iterations

    assert chunk_iterations(0, 100, 3000) == 101  # iterations 0..100: rsl-rl's periodic and final saves coincide
    assert chunk_iterations(101, 100, 3000) == 100  # 101..200
    assert chunk_iterations(2950, 100, 3000) == 50  # never past --max-iterations
    assert chunk_iterations(101, 100, 3000, seconds_left=600.0, seconds_per_it=0.5) == 100  # the deadline is far
    assert chunk_iterations(101, 100, 3000, seconds_left=12.0, seconds_per_it=0.5) == 24  # what fits before it
    assert chunk_iterations(101, 100, 3000, seconds_left=-3.0, seconds_per_it=0.5) == 1  # past it: one, then the stop
    assert chunk_iterations(101, 100, 3000, seconds_left=12.0) == 100  # no timing yet (the first chunk)


def test_a_tf32_update_holds_tf32_for_the_update_alone_and_puts_the_setting_back():
    from hfplp_newton.rl.runner import update_in_tf32

    seen = []

    class Alg:
        fail = False

        def update(self):
            seen.append(torch.backends.cuda.matmul.allow_tf32)
            if self.fail:
                raise RuntimeError("update failed")
            return {"loss": 1.0}

    before = torch.backends.cuda.matmul.allow_tf32
    try:
        torch.backends.cuda.matmul.allow_tf32 = False
        alg = Alg()
        update_in_tf32(alg)
        assert alg.update() == {"loss": 1.0} and seen == [True]
        assert torch.backends.cuda.matmul.allow_tf32 is False  # the rollout after it runs in full float32
        alg.fail = True
        with pytest.raises(RuntimeError, match="update failed"):
            alg.update()
        assert seen == [True, True] and torch.backends.cuda.matmul.allow_tf32 is False
    finally:
        torch.backends.cuda.matmul.allow_tf32 = before


def test_the_tf32_setting_reaches_the_runner():
    from hfplp_newton.env import LocomotionEnv
    from hfplp_newton.rl.runner import make_runner

    cfg = load_task("hfplp", ["env.terrain.kind=plane", "train.tf32_update=true"])
    cfg.env.num_envs = 2
    runner = make_runner(cfg, LocomotionEnv(cfg.env, "cpu"), "cpu", verbose=False)
    assert runner.alg.update.__name__ == "tf32_update"
    cfg.train.tf32_update = False
    plain = make_runner(cfg, LocomotionEnv(cfg.env, "cpu"), "cpu", verbose=False)
    assert plain.alg.update.__name__ != "tf32_update"
