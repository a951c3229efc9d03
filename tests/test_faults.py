"""Long runs survive faults: termination signals, non-finite worlds, contact overflow, kill + resume."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import time

import torch

from .conftest import TINY_TRAIN, make_env


def test_sigterm_ends_training_with_a_checkpoint_to_resume(tmp_path):
    """`timeout` and a machine's shutdown send SIGTERM: like Ctrl-C, it saves the last finished iteration."""
    from hfplp_newton.rl.runner import list_checkpoints

    args = [*TINY_TRAIN, "--max-iterations", "1000", "--set", "train.save_interval=1000", "--logdir", str(tmp_path)]
    proc = subprocess.Popen([sys.executable, "-m", "hfplp_newton.tools.train", "--task", "hfplp", *args],
                            stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
    progress = None
    deadline = time.monotonic() + 240.0
    while time.monotonic() < deadline and proc.poll() is None:
        found = [os.path.join(r, "progress.csv") for r, _, files in os.walk(tmp_path) if "progress.csv" in files]
        if found and sum(1 for _ in open(found[0])) >= 4:  # header + 3 iterations
            progress = found[0]
            break
        time.sleep(0.5)
    assert progress is not None, "training did not get going"
    proc.send_signal(signal.SIGTERM)
    out, _ = proc.communicate(timeout=120)
    assert proc.returncode == 0, out
    run_dir = os.path.dirname(progress)
    assert "interrupted after iteration" in out and f"--resume {run_dir}" in out
    saved = [it for it, _ in list_checkpoints(run_dir)]
    assert saved[0] == 0 and len(saved) == 2 and saved[1] >= 2  # model_0 and the last finished iteration


def test_a_non_finite_world_resets_alone_and_the_others_are_untouched():
    """A NaN in one world's joint velocities ends that world's episode (logged as non_finite); the other
    worlds step exactly as in a run without it (MuJoCo-Warp solves the worlds together)."""

    def run(inject: bool):
        env = make_env(3, overrides=["env.robot.init_base_vel=0.0"])
        zero = torch.zeros(3, env.num_actions)
        env.step(zero)
        if inject:
            env.sim.joint_qd[1, 8] = float("nan")
        _, _, done, extras = env.step(zero)
        trace = [env.base_pos.clone()]
        for _ in range(10):
            _, _, d, _ = env.step(zero)
            trace.append(env.base_pos.clone())
            assert torch.isfinite(env.sim.joint_q).all() and torch.isfinite(env.sim.joint_qd).all()
            assert not d.any()
        return done, extras, torch.stack(trace)

    done, extras, trace = run(inject=True)
    _, _, clean = run(inject=False)
    assert done.tolist() == [False, True, False]
    assert extras["log"]["Episode_Termination/non_finite"].item() == 1.0  # the one episode that ended
    torch.testing.assert_close(trace[:, [0, 2]], clean[:, [0, 2]], rtol=0.0, atol=0.0)


def test_dropped_contacts_are_counted_and_logged_or_raise():
    import pytest

    from hfplp_newton.sim import ContactCapacityError

    small = ["env.sim.nconmax=1", "env.sim.overflow_check_interval=1"]  # four feet on the ground need four contacts
    env = make_env(1, overrides=small)
    zero = torch.zeros(1, env.num_actions)
    calls = []
    env.sim.on_first_contact_overflow = lambda: calls.append(env.sim.contact_overflows)
    counts = []
    for _ in range(30):  # the robot spawns above the ground and lands within half a second
        _, _, _, extras = env.step(zero)
        counts.append(extras["log"]["Metrics/contact_overflows"].item())
    assert counts[-1] == env.sim.contact_overflows > 10 and counts == sorted(counts)  # counted once per check, never lost
    assert calls == [1]  # once, at the first
    raising = make_env(1, overrides=[*small, 'env.sim.on_contact_overflow="raise"'])
    with pytest.raises(ContactCapacityError, match="env.sim.nconmax"):
        for _ in range(30):
            raising.step(zero)


def test_training_goes_on_through_dropped_contacts_from_a_checkpoint(tmp_path, monkeypatch):
    """Injected: the capacity check finds dropped contacts from the sixth check on (one check per iteration)."""
    from hfplp_newton.rl.logging import read_progress
    from hfplp_newton.rl.runner import list_checkpoints
    from hfplp_newton.sim import Simulation
    from hfplp_newton.tools.train import parse_args, train

    checks = [0]

    def overflow_from_the_sixth(self):
        checks[0] += 1
        return "injected overflow; raise env.sim.nconmax" if checks[0] >= 6 else None

    monkeypatch.setattr(Simulation, "contact_overflow_message", overflow_from_the_sixth)
    args = [*TINY_TRAIN, "--max-iterations", "8", "--set", "train.save_interval=100", "--logdir", str(tmp_path),
            "--set", "train.num_steps_per_env=2", "--set", "env.sim.overflow_check_interval=2"]
    summary, _ = train(parse_args(["--task", "hfplp", *args]))
    rows = read_progress(os.path.join(summary["run_dir"], "progress.csv"))
    assert summary["iterations"] == 8 and len(rows) == 8  # it went on
    assert [r["contact_overflows"] for r in rows][4:] == [0.0, 1.0, 2.0, 3.0]  # one check per iteration
    # rsl-rl's model_0 and the end, plus the last iteration finished before the first overflow (in iteration 5)
    assert [it for it, _ in list_checkpoints(summary["run_dir"])] == [0, 4, 7]


def test_a_killed_run_resumes_as_the_same_run(tmp_path):
    """SIGKILL (no handler runs), then --resume: weights, normalizers, optimizer state, curricula and the
    force ramp are the checkpoint's."""
    from hfplp_newton.rl.runner import find_checkpoint, list_checkpoints, load_checkpoint
    from hfplp_newton.tools.train import parse_args, train

    ramp = ["--set", "env.disturbance.enabled=true", "--set", "env.disturbance.curriculum_steps=1000",
            "--set", "env.commands.curriculum=true", "--set", "train.actor.obs_normalization=true",
            "--set", "train.critic.obs_normalization=true"]
    args = [*TINY_TRAIN, "--max-iterations", "1000", "--set", "train.save_interval=2", "--logdir", str(tmp_path), *ramp]
    proc = subprocess.Popen([sys.executable, "-m", "hfplp_newton.tools.train", "--task", "hfplp", *args],
                            stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    deadline, ckpt = time.monotonic() + 240.0, None
    while time.monotonic() < deadline and ckpt is None:
        found = [os.path.join(r, "model_4.pt") for r, _, files in os.walk(tmp_path) if "model_6.pt" in files]
        ckpt = found[0] if found else None  # model_4 is complete once model_6 is being written
        time.sleep(0.5)
    proc.kill()
    proc.wait(timeout=60)
    assert ckpt is not None, "training did not get going"
    run_dir = os.path.dirname(ckpt)
    for iteration, path in list_checkpoints(run_dir):  # back to model_4: as if the kill had come before model_6
        if iteration > 4:
            os.remove(path)
    saved = load_checkpoint(ckpt, "cpu")
    # resume for zero further iterations: the runner as the checkpoint left it
    _, runner = train(parse_args(["--resume", run_dir, *TINY_TRAIN, "--max-iterations", "5"]))
    assert find_checkpoint(run_dir).endswith("model_4.pt") and runner.current_learning_iteration == 5
    for key, module in (("actor_state_dict", runner.alg.actor), ("critic_state_dict", runner.alg.critic)):
        state = module.state_dict()
        assert any("normalizer" in k for k in state), f"{key}: no observation normalizer to check"
        for k, v in saved[key].items():
            torch.testing.assert_close(state[k], v, rtol=0.0, atol=0.0, msg=f"{key}[{k}]")
    opt_now, opt_saved = runner.alg.optimizer.state_dict(), saved["optimizer_state_dict"]
    assert opt_now["param_groups"][0]["lr"] == opt_saved["param_groups"][0]["lr"]
    for idx, st in opt_saved["state"].items():
        for k, v in st.items():
            torch.testing.assert_close(opt_now["state"][idx][k], v, rtol=0.0, atol=0.0)
    env = runner.env.env
    curricula = saved["infos"]["env_state"]
    torch.testing.assert_close(env.sim.disturbance.force_scale, curricula["disturbance"]["force_scale"].to(env.device))
    assert 0.0 < float(env.sim.disturbance.force_scale[0]) < 1.0  # mid-ramp
    assert env.commands_manager.state_dict().keys() == curricula["commands"].keys()
    for k, v in curricula["commands"].items():
        torch.testing.assert_close(env.commands_manager.state_dict()[k], v)
