"""play and export on a freshly trained tiny checkpoint."""


import pytest
import torch

from hfplp_newton.tools.export import export
from hfplp_newton.tools.play import main as play_main


@pytest.fixture()
def run_dir(tiny_hfplp_run):
    return tiny_hfplp_run


def test_play_records_usd(run_dir, tmp_path, capsys):
    out = tmp_path / "walk.usda"
    code = play_main([run_dir, "--device", "cpu", "--num-envs", "2", "--seconds", "0.5", "--command", "1", "0", "0",
                      "--usd", str(out), "--fps", "25"])
    assert code == 0
    text = out.read_text()
    assert text.startswith("#usda") and "timeSamples" in text
    assert "velocity tracking error" in capsys.readouterr().out


def test_walk_test_rows_per_checkpoint(run_dir, tmp_path, capsys):
    import csv

    from hfplp_newton.evaluation.joint_report import stance_row
    from hfplp_newton.tools.play import WALK_COLUMNS

    out = tmp_path / "walk.csv"
    args = [run_dir, "--device", "cpu", "--num-envs", "2", "--seconds", "0.2", "--settle", "0.1"]
    code = play_main([*args, "--walk-test", str(out)])
    assert code == 0
    reader = csv.DictReader(out.open())
    rows = list(reader)
    assert tuple(reader.fieldnames) == WALK_COLUMNS
    assert [int(r["iteration"]) for r in rows] == [0, 1]  # save_interval 1: model_0.pt and model_1.pt
    for r in rows:
        walks = float(r["vel_tracking_error_mps"]) < 0.2 and int(r["falls"]) == 0
        assert int(r["walks"]) == walks and float(r["wall_time_s"]) >= 0.0
        assert float(r["stance_rms_q_err_rad"]) > 0.0 and 0.0 < float(r["stance_tau_ff_share"]) < 1.0
        # the speed along the command is at most what the error leaves of it (|v| >= |v_cmd| - error)
        assert float(r["speed_mps"]) >= 1.0 - float(r["vel_tracking_error_mps"]) - 1e-6
        # the median time of the envs' first falls: NaN when none fell, else within the walk
        first = float(r["median_first_fall_s"])
        assert (first != first) if int(r["falls"]) == 0 else 0.0 < first <= 0.2 + 1e-9
    # an untrained policy standing still at a 1 m/s command is about 1 m/s off, and makes no speed
    assert float(rows[0]["vel_tracking_error_mps"]) > 0.5 and abs(float(rows[0]["speed_mps"])) < 0.5
    assert "no checkpoint walks yet" in capsys.readouterr().out
    # every checkpoint walks in an env of its own: its stance columns are the joint report's all-legs stance row
    # of the same walk from a fresh env, the second checkpoint's too (not a walk that follows the first one's)
    for row, ckpt in zip(rows, ("model_0.pt", "model_1.pt")):
        joints = tmp_path / f"joints_{ckpt}.csv"
        assert play_main([f"{run_dir}/{ckpt}", *args[1:], "--joint-report", str(joints)]) == 0
        stance = stance_row(list(csv.DictReader(joints.open())))
        for col in ("rms_q_err_rad", "tau_ff_share"):
            assert float(row[f"stance_{col}"]) == pytest.approx(float(stance[col]), rel=1e-9)
    # again, with a row of a pruned checkpoint in the table: it stays, the tested ones are replaced
    with out.open("a") as f:
        f.write("7,9.5,0.1,0,1,0.05,0.6,0.95\n")
    assert play_main([*args, "--walk-test", str(out)]) == 0
    again = list(csv.DictReader(out.open()))
    assert [int(r["iteration"]) for r in again] == [0, 1, 7]
    assert float(again[-1]["stance_tau_ff_share"]) == 0.6 and float(again[-1]["speed_mps"]) == 0.95
    assert "walks from iteration 7 at 10 s" in capsys.readouterr().out
    # a table written before the stance columns is still read: its kept rows get NaN there
    old = tmp_path / "old.csv"
    old.write_text(",".join(WALK_COLUMNS[:5]) + "\n7,9.5,0.1,0,1\n")
    assert play_main([*args, "--walk-test", str(old)]) == 0
    kept = list(csv.DictReader(old.open()))[-1]
    assert int(kept["iteration"]) == 7 and kept["stance_rms_q_err_rad"] == "nan" and kept["speed_mps"] == "nan"
    # and one written before the speed column
    old.write_text(",".join(WALK_COLUMNS[:7]) + "\n7,9.5,0.1,0,1,0.05,0.6\n")
    assert play_main([*args, "--walk-test", str(old)]) == 0
    kept = list(csv.DictReader(old.open()))[-1]
    assert kept["stance_tau_ff_share"] == "0.6" and kept["speed_mps"] == "nan"
    # and one written before the first-fall column
    old.write_text(",".join(WALK_COLUMNS[:8]) + "\n7,9.5,0.1,0,1,0.05,0.6,0.95\n")
    assert play_main([*args, "--walk-test", str(old)]) == 0
    kept = list(csv.DictReader(old.open()))[-1]
    assert kept["speed_mps"] == "0.95" and kept["median_first_fall_s"] == "nan"
    (tmp_path / "other.csv").write_text("a,b\n1,2\n")
    assert play_main([run_dir, "--walk-test", str(tmp_path / "other.csv")]) == 2
    assert "not a walk-test table" in capsys.readouterr().err


def test_reward_report_charges_the_exploration_noise(run_dir, tmp_path, capsys):
    import csv

    from hfplp_newton.evaluation.reward_report import REWARD_REPORT_COLUMNS

    out = tmp_path / "rewards.csv"
    assert play_main([run_dir, "--device", "cpu", "--num-envs", "2", "--seconds", "0.3", "--reward-report", str(out),
                      "--set", 'env.rewards.action_terms_target="sampled"']) == 0
    reader = csv.DictReader(out.open())
    rows = {r["term"]: r for r in reader}
    assert tuple(reader.fieldnames) == REWARD_REPORT_COLUMNS and {"total", "clipped_steps", "action_rate"} <= set(rows)
    # an untrained policy's mean action barely moves; its samples (std 1) jump every step
    rate = rows["action_rate"]
    assert float(rate["sampled_per_s"]) < 10 * float(rate["mean_action_per_s"]) < 0.0
    assert "reward report of" in capsys.readouterr().out
    # charged on the mean action, the sampled rollout's action_rate loses the noise's share
    assert play_main([run_dir, "--device", "cpu", "--num-envs", "2", "--seconds", "0.3", "--reward-report", str(out),
                      "--set", 'env.rewards.action_terms_target="mean"']) == 0
    on_mean = {r["term"]: r for r in csv.DictReader(out.open())}["action_rate"]
    assert float(rate["sampled_per_s"]) < 10 * float(on_mean["sampled_per_s"]) < 0.0


def test_export_matches_policy(run_dir, tmp_path):
    from hfplp_newton.env import LocomotionEnv
    from hfplp_newton.rl.policy import load_policy, load_run_config

    paths = export(run_dir, str(tmp_path), ["jit"])
    jit = torch.jit.load(paths[0])
    cfg, ckpt = load_run_config(run_dir)
    cfg.env.num_envs = 2
    env = LocomotionEnv(cfg.env, "cpu")
    policy, _ = load_policy(cfg, ckpt, env, "cpu")
    from tensordict import TensorDict

    obs = env.get_observations()
    with torch.no_grad():
        expected = policy(TensorDict(dict(obs), batch_size=[2]))
        torch.testing.assert_close(jit(obs["policy"]), expected)


def test_a_gpu_run_with_the_env_step_graph_plays_on_cpu(run_dir, tmp_path, capsys):
    import json
    import shutil

    from hfplp_newton.rl.policy import load_run_config

    gpu_run = tmp_path / "gpu_run"
    shutil.copytree(run_dir, gpu_run)
    saved = json.loads((gpu_run / "config.json").read_text())
    saved["env"]["sim"]["capture_env_step"] = True  # as trained on a GPU
    (gpu_run / "config.json").write_text(json.dumps(saved))

    cfg, _ = load_run_config(str(gpu_run), [], "cpu")
    assert cfg.env.sim.capture_env_step is False and "CUDA only" in capsys.readouterr().out
    assert load_run_config(str(gpu_run), [], "cuda:0")[0].env.sim.capture_env_step is True
    # asked for explicitly, it stays on, and the env then refuses the CPU with its own message
    assert load_run_config(str(gpu_run), ["env.sim.capture_env_step=true"], "cpu")[0].env.sim.capture_env_step is True
    assert load_run_config(str(gpu_run), ["env.sim={capture_env_step=true}"], "cpu")[0].env.sim.capture_env_step is True
    assert play_main([str(gpu_run), "--device", "cpu", "--num-envs", "2", "--seconds", "0.1"]) == 0


def test_play_missing_checkpoint(capsys):
    assert play_main(["does/not/exist", "--device", "cpu"]) == 2
    assert "checkpoint not found" in capsys.readouterr().err


@pytest.mark.parametrize("variant", ["DreamWaQ-FT", "HFPLP-DAAC", "checkpoints/hfplp_daac_wo_do"])
def test_export_with_estimator_or_observer(variant, tiny_variants, tmp_path):
    """DreamWaQ's export carries its CENet, DAAC's its DO (none for w/o DO); each matches the live policy."""
    import os

    from tensordict import TensorDict

    from hfplp_newton.rl.policy import load_policy, load_run_config
    from hfplp_newton.tasks import make_env

    run = tiny_variants.get(variant) or os.path.join(os.path.dirname(__file__), "..", variant)
    jit = torch.jit.load(export(run, str(tmp_path), ["jit"])[0])
    cfg, ckpt = load_run_config(run, ["env.terrain.kind=plane"])
    cfg.env.num_envs = 2
    env = make_env(cfg, "cpu")
    policy, runner = load_policy(cfg, ckpt, env, "cpu")
    obs = env.get_observations()
    flat = torch.cat([obs[g] for g in runner.cfg["obs_groups"]["actor"]], dim=-1)
    with torch.no_grad():
        torch.testing.assert_close(jit(flat), policy(TensorDict(dict(obs), batch_size=[2])))


def test_play_a_daac_run_on_its_frozen_base(tiny_variants, capsys):
    code = play_main([tiny_variants["HFPLP-DAAC"], "--device", "cpu", "--num-envs", "2", "--seconds", "0.2"])
    assert code == 0 and "velocity tracking error" in capsys.readouterr().out


@pytest.mark.parametrize("variant", ["HFPLP-FT", "DreamWaQ-FT"])
def test_joint_report_writes_a_row_per_leg_and_phase(variant, tiny_variants, tmp_path, capsys):
    import csv

    from hfplp_newton.evaluation.joint_report import JOINT_REPORT_COLUMNS

    out = tmp_path / "joints.csv"
    assert play_main([tiny_variants[variant], "--device", "cpu", "--num-envs", "2", "--seconds", "0.6", "--settle", "0.2",
                      "--joint-report", str(out)]) == 0
    rows = list(csv.DictReader(out.open()))
    assert tuple(rows[0]) == JOINT_REPORT_COLUMNS
    groups = [(leg, "all") for leg in ("FL", "FR", "RL", "RR", "all")] + [("all", t) for t in ("hip", "thigh", "calf")]
    assert [(r["leg"], r["joint"], r["phase"]) for r in rows] == [(*g, p) for g in groups for p in ("stance", "swing")]
    shares = [float(r["tau_ff_share"]) for r in rows if int(r["samples"])]
    if variant == "DreamWaQ-FT":
        assert shares and all(s == 0.0 for s in shares)  # position actions: the PD term is all
    else:
        assert any(s > 0.0 for s in shares)
    assert "tau_ff share" in capsys.readouterr().out
    assert play_main([tiny_variants[variant], "--joint-report", str(out), "--settle", "5", "--seconds", "1"]) == 2


def test_an_oracle_run_trains_and_its_export_is_refused_in_one_line_while_a_teacher_run_exports(tmp_path, capsys):
    from hfplp_newton.tools.export import main as export_main
    from hfplp_newton.tools.train import parse_args, train

    from .conftest import TINY_TRAIN, assert_one_error_line

    runs = {}
    for velocity in ("oracle", "teacher"):
        result, _ = train(parse_args(["--task", "dreamwaq", "--logdir", str(tmp_path / velocity), *TINY_TRAIN,
                                      "--max-iterations", "1", "--set", f"train.actor.velocity_input={velocity}"]))
        runs[velocity] = result["run_dir"]
    capsys.readouterr()
    assert export_main([runs["oracle"], "--out", str(tmp_path / "x"), "--format", "jit"]) == 2
    assert_one_error_line(capsys, "hfplp-export", "cannot be exported")
    assert export_main([runs["teacher"], "--out", str(tmp_path / "t"), "--format", "jit"]) == 0
    assert (tmp_path / "t" / "policy.pt").is_file()


def test_the_walk_tests_first_fall_times_count_each_env_once_from_the_reset():
    """Hand-made falls: env 1 falls at the second step and again at the third (after its reset), env 2 at the third;
    env 0 never. Each fallen env's first fall, in seconds after the reset (the step's end), sorted."""
    from types import SimpleNamespace

    from hfplp_newton.tools.play import JointSamples

    env = SimpleNamespace(num_envs=3, device="cpu", dt=0.02)
    cfg = SimpleNamespace(env=SimpleNamespace(robot=SimpleNamespace(foot_shapes=["go2/FL_foot"])))
    joints = JointSamples(env, cfg)
    for fell in ([False, False, False], [False, True, False], [False, True, True], [False, False, False]):
        joints.add(torch.tensor(fell), keep=False)
    assert joints.first_fall_times() == pytest.approx([0.04, 0.06])
    assert joints.fallen == 2
