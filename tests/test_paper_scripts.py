"""The protocol scripts compose their runs (TRAIN=echo: no physics): stage2_paper.sh each variant from its base,
stage1_closing.sh the closing phase from the stage-1 run, estimator_finetune.sh the estimator A/B from each seed's
base."""

import os
import subprocess

import pytest

_HERE = os.path.join(os.path.dirname(__file__), "..", "tools", "experiments")
_SCRIPT = os.path.join(_HERE, "stage2_paper.sh")
_CLOSING = os.path.join(_HERE, "stage1_closing.sh")
_ESTIMATOR = os.path.join(_HERE, "estimator_finetune.sh")


def _run(out, *variants, env=None):
    bases = [str(out / "h_base"), str(out / "d_base")]
    for b in bases:
        os.makedirs(b, exist_ok=True)
    return subprocess.run(["bash", _SCRIPT, str(out / "s2"), *bases, *variants], capture_output=True, text=True,
                          env={**os.environ, "TRAIN": "echo", "SEEDS": "1 2", **(env or {})})


def _line(out, task, seed):
    return (out / "s2" / f"{task}_seed{seed}.log").read_text()


def test_each_variant_starts_from_its_base_under_the_forces_and_the_paper_terms(tmp_path):
    r = _run(tmp_path)
    assert r.returncode == 0, r.stderr
    for task, how, base in (("hfplp_ft", "--fine-tune", "h_base"), ("dreamwaq_ft", "--fine-tune", "d_base"),
                            ("hfplp_daac", "--base", "h_base"), ("hfplp_daac_wo_do", "--base", "h_base"),
                            ("dreamwaq_daac", "--base", "d_base")):
        for seed in (1, 2):
            line = _line(tmp_path, task, seed)
            assert f"--task {task} {how} {tmp_path / base} " in line
            assert f"--seed {seed} --run-name seed{seed}" in line and "env.disturbance.enabled=true" in line
            assert ("env.rewards.weights.joint_tracking=-0.2" in line) == task.startswith("hfplp")
            assert "env.rewards.weights.smoothness=-0.01" in line


def test_an_hfplp_base_with_the_pd_split_gives_its_variants_the_same_split(tmp_path):
    import json

    (tmp_path / "h_base").mkdir()
    (tmp_path / "h_base" / "config.json").write_text(json.dumps({"env": {"actuator": {"pd_fraction": 0.25}}}))
    (tmp_path / "d_base").mkdir()
    (tmp_path / "d_base" / "config.json").write_text(json.dumps({"env": {"actuator": {"mode": "position"}}}))
    assert _run(tmp_path).returncode == 0
    for task in ("hfplp_ft", "hfplp_daac", "hfplp_daac_wo_do", "dreamwaq_ft", "dreamwaq_daac"):
        line = _line(tmp_path, task, 1)
        assert ("--set env.actuator.pd_fraction=0.25" in line) == task.startswith("hfplp"), (task, line)
    # a base without the split (every committed one before 2026-12-25) adds nothing
    (tmp_path / "h_base" / "config.json").write_text(json.dumps({"env": {"actuator": {"mode": "hybrid"}}}))
    assert _run(tmp_path).returncode == 0
    assert "pd_fraction" not in _line(tmp_path, "hfplp_daac", 1)


def test_an_existing_run_is_resumed(tmp_path):
    run = tmp_path / "s2" / "hfplp_daac" / "2026-12-20_06-00-00_seed2"
    run.mkdir(parents=True)
    (run / "model_300.pt").touch()
    failed = tmp_path / "s2" / "hfplp_daac" / "2026-12-20_07-00-00_seed2"  # stopped before its first checkpoint
    failed.mkdir()
    assert _run(tmp_path, "hfplp_daac", env={"MAXIT": "1200"}).returncode == 0
    assert _line(tmp_path, "hfplp_daac", 2).split()[:4] == ["--resume", str(run), "--max-iterations", "1200"]
    assert _line(tmp_path, "hfplp_daac", 1).startswith("--task hfplp_daac --base")


def test_a_bad_variant_or_base_is_named_and_nothing_starts(tmp_path):
    r = _run(tmp_path, "hfplp_ft", "hfplp_fx")
    assert r.returncode == 2 and "unknown variant hfplp_fx" in r.stderr
    assert not (tmp_path / "s2" / "hfplp_ft_seed1.log").exists()
    r = subprocess.run(["bash", _SCRIPT, str(tmp_path / "s2"), str(tmp_path / "nope"), str(tmp_path)],
                       capture_output=True, text=True, env={**os.environ, "TRAIN": "echo"})
    assert r.returncode == 2 and "no stage-1 base" in r.stderr and "nope" in r.stderr


def test_a_call_that_only_resumes_needs_no_base_and_a_fresh_run_names_its_missing_one(tmp_path):
    for seed in (1, 2):
        run = tmp_path / "s2" / "dreamwaq_ft" / f"2026-12-24_00-51-49_seed{seed}"
        run.mkdir(parents=True)
        (run / "model_509.pt").touch()
    args = ["bash", _SCRIPT, str(tmp_path / "s2"), str(tmp_path / "no_h"), str(tmp_path / "no_d")]
    env = {**os.environ, "TRAIN": "echo", "SEEDS": "1 2"}
    r = subprocess.run([*args, "dreamwaq_ft"], capture_output=True, text=True, env=env)
    assert r.returncode == 0, r.stderr
    assert _line(tmp_path, "dreamwaq_ft", 2).startswith(f"--resume {tmp_path}/s2/dreamwaq_ft/2026-12-24_00-51-49_seed2")
    r = subprocess.run([*args, "dreamwaq_ft", "dreamwaq_daac"], capture_output=True, text=True, env=env)
    assert r.returncode == 2 and f"no stage-1 base {tmp_path / 'no_d'} for dreamwaq_daac seed 1" in r.stderr
    assert not (tmp_path / "s2" / "dreamwaq_daac_seed1.log").exists()


def _close(out, **env):
    return subprocess.run(["bash", _CLOSING, str(out)], capture_output=True, text=True,
                          env={**os.environ, "TRAIN": "echo", **env})


def test_the_closing_phase_fine_tunes_each_stage1_run_on_the_sampled_charge(tmp_path):
    runs = tmp_path / "logs" / "hfplp"
    for seed in (1, 2):
        (runs / f"2026-12-20_05-04-06_paper_s{seed}").mkdir(parents=True)
        (runs / f"2026-12-20_05-04-06_paper_s{seed}" / "model_2000.pt").touch()
    assert _close(tmp_path, SEEDS="1 2").returncode == 0
    for seed in (1, 2):
        line = (tmp_path / f"hfplp_closing_s{seed}.log").read_text()
        assert f"--fine-tune {runs}/2026-12-20_05-04-06_paper_s{seed} " in line and f"--run-name closing_s{seed}" in line
        # the paper's terms first, then their sampled charge: the later --set wins
        assert line.index('action_terms_target="mean"') < line.index('action_terms_target="sampled"')
        assert line.index('joint_tracking_target="mean"') < line.index('joint_tracking_target="sampled"')
        assert "env.disturbance.enabled=false" in line
        assert "train.algorithm.learning_rate=1.7e-4" in line  # where stage 1's schedule ended, not 1e-3
    assert _close(tmp_path / "lr", SEEDS="1", LR="5e-5").returncode == 2  # no stage-1 run there
    (tmp_path / "lr" / "logs" / "hfplp" / "2026-12-20_paper_s1").mkdir(parents=True)
    (tmp_path / "lr" / "logs" / "hfplp" / "2026-12-20_paper_s1" / "model_9.pt").touch()
    assert _close(tmp_path / "lr", SEEDS="1", LR="5e-5").returncode == 0
    assert "train.algorithm.learning_rate=5e-5 " in (tmp_path / "lr" / "hfplp_closing_s1.log").read_text()
    closing = runs / "2026-12-20_06-00-00_closing_s1"
    closing.mkdir()
    (closing / "model_50.pt").touch()
    assert _close(tmp_path, SEEDS="1", ITERS="500").returncode == 0
    assert (tmp_path / "hfplp_closing_s1.log").read_text().split()[:4] == ["--resume", str(closing), "--max-iterations", "500"]


def test_an_arm_of_the_closing_phase_runs_under_its_own_name_with_its_settings(tmp_path):
    runs = tmp_path / "logs" / "hfplp"
    (runs / "2026-12-20_05-04-06_paper_s1").mkdir(parents=True)
    (runs / "2026-12-20_05-04-06_paper_s1" / "model_2000.pt").touch()
    (runs / "2026-12-20_06-00-00_closing_s1").mkdir()  # the plain closing run: the arm must not resume it
    (runs / "2026-12-20_06-00-00_closing_s1" / "model_50.pt").touch()
    extra = "--set env.domain_rand.kp_factor=[0.5,2.0]"
    assert _close(tmp_path, SEEDS="1", NAME="closing_kp", EXTRA=extra).returncode == 0
    line = (tmp_path / "hfplp_closing_kp_s1.log").read_text()
    assert "--fine-tune" in line and "--resume" not in line and "--run-name closing_kp_s1" in line and extra in line
    r = _close(tmp_path, SEEDS="1", NAME="kp/../x")
    assert r.returncode == 2 and "NAME must be letters, digits and _, got 'kp/../x'" in r.stderr


def test_the_closing_phase_needs_its_stage1_run(tmp_path):
    (tmp_path / "logs" / "hfplp" / "2026-12-20_05-04-06_paper_s1").mkdir(parents=True)
    (tmp_path / "logs" / "hfplp" / "2026-12-20_05-04-06_paper_s1" / "model_2000.pt").touch()
    r = _close(tmp_path, SEEDS="1 2")
    assert r.returncode == 2 and "_paper_s2" in r.stderr
    assert not (tmp_path / "hfplp_closing_s1.log").exists()  # nothing starts before every seed is checked


def _estimator(out, *bases, **env):
    return subprocess.run(["bash", _ESTIMATOR, str(out), *bases], capture_output=True, text=True,
                          env={**os.environ, "TRAIN": "echo", **env})


def test_the_estimator_ab_fine_tunes_each_seed_base_in_every_arm(tmp_path):
    bases = [tmp_path / "d1", tmp_path / "d2"]
    for b in bases:
        b.mkdir()
    assert _estimator(tmp_path / "est", *map(str, bases), ARMS="shared detached oracle teacher").returncode == 0
    for seed, base in ((1, bases[0]), (2, bases[1])):
        for arm, detach, velocity in (("shared", "false", "estimate"), ("detached", "true", "estimate"),
                                      ("oracle", "false", "oracle"), ("teacher", "true", "teacher")):
            line = (tmp_path / "est" / f"dreamwaq_est_{arm}_s{seed}.log").read_text()
            assert f"--task dreamwaq --fine-tune {base} " in line and f"--seed {seed} --run-name est_{arm}_s{seed}" in line
            assert f"train.actor.detach_velocity={detach}" in line and "env.disturbance.enabled=false" in line
            assert f"train.actor.velocity_input={velocity}" in line
            assert "env.rewards.weights.smoothness=-0.01" in line and "joint_tracking=-0.2" not in line
            assert "train.critic_warmup_iterations=20" in line  # the seed-2 bases are actor-only


@pytest.mark.parametrize("arm, setting, key", [
    ("odometry_wide", "env.commands.lin_vel_x=[-1.5,1.5]", "lin_vel_x"),  # commands to ±1.5 m/s
    ("odometry_20n", "env.observations.odometry_contact_force=20", "odometry_contact_force"),  # a foot stands from 20 N
])
def test_each_odometry_variant_arm_is_the_odometry_arm_with_one_setting_more(tmp_path, arm, setting, key):
    (tmp_path / "d1").mkdir()
    assert _estimator(tmp_path / "est", str(tmp_path / "d1"), ARMS=f"odometry {arm}").returncode == 0
    plain = (tmp_path / "est" / "dreamwaq_est_odometry_s1.log").read_text()
    variant = (tmp_path / "est" / f"dreamwaq_est_{arm}_s1.log").read_text()
    assert f"--run-name est_{arm}_s1" in variant and "train.actor.velocity_input=odometry" in variant
    assert setting in variant and key not in plain
    # one change: the same arguments once the run names and the setting are left out
    strip = lambda line: line.replace(f"est_{arm}_s1", "est_odometry_s1").replace(f" --set {setting}", "")
    assert strip(variant) == plain


def test_the_estimator_ab_names_a_bad_arm_or_base_and_starts_nothing(tmp_path):
    (tmp_path / "d1").mkdir()
    r = _estimator(tmp_path / "est", str(tmp_path / "d1"), ARMS="shared frozen")
    assert r.returncode == 2 and "unknown arm 'frozen'" in r.stderr
    r = _estimator(tmp_path / "est", str(tmp_path / "d1"), str(tmp_path / "nope"))
    assert r.returncode == 2 and "nope" in r.stderr
    assert not list((tmp_path / "est").glob("*.log"))


def test_the_evaluation_over_seeds_names_one_checkpoint_per_seed_and_refuses_a_missing_seed(tmp_path):
    script = os.path.join(_HERE, "eval_stage2_seeds.sh")
    log = tmp_path / "eval.log"
    stand_in = tmp_path / "eval"
    # one write per call (the two halves run side by side)
    stand_in.write_text(f'#!/usr/bin/env bash\nline=""; for a in "$@"; do line="$line$a|"; done; echo "$line" >> {log}\n')
    stand_in.chmod(0o755)
    env = {**os.environ, "EVAL": str(stand_in)}
    r = subprocess.run(["bash", script, str(tmp_path / "out"), "", "_s2"], capture_output=True, text=True, env=env)
    assert r.returncode == 0, r.stderr
    calls = log.read_text().splitlines()
    assert len(calls) == 3 and "--report-only" in calls[2]
    for call in calls:
        args = call.split("|")
        assert "HFPLP-DAAC w/o DO=checkpoints/hfplp_daac_wo_do_rough,checkpoints/hfplp_daac_wo_do_rough_s2" in args
        assert "DreamWaQ=checkpoints/dreamwaq_rough" in args
    halves = sorted((set(c.split("|")) for c in calls[:2]), key=lambda a: "payload" in a)  # in either order
    assert {"joint_tracking", "random_forces"} <= halves[0] and {"payload", "return"} <= halves[1]
    r = subprocess.run(["bash", script, str(tmp_path / "out"), "", "_s9"], capture_output=True, text=True, env=env)
    assert r.returncode == 2 and "no checkpoint folder checkpoints/dreamwaq_ft_rough_s9" in r.stderr
    # a series of its own: each family's folders by its tag, the stage-1 rows from their bases
    log.unlink()
    series = {**env, "HFPLP_TAG": "_rough_split", "DREAMWAQ_TAG": "_rough_197m", "HFPLP_BASE": "checkpoints/hfplp_rough_split"}
    r = subprocess.run(["bash", script, str(tmp_path / "out"), ""], capture_output=True, text=True, env=series)
    assert r.returncode == 0, r.stderr
    args = log.read_text().splitlines()[0].split("|")
    assert "HFPLP-FT=checkpoints/hfplp_ft_rough_split" in args and "DreamWaQ-DAAC=checkpoints/dreamwaq_daac_rough_197m" in args
    assert "HFPLP=checkpoints/hfplp_rough_split" in args and "DreamWaQ=checkpoints/dreamwaq_rough" in args
    r = subprocess.run(["bash", script, str(tmp_path / "out"), ""], capture_output=True, text=True,
                       env={**series, "HFPLP_BASE": "checkpoints/nope"})
    assert r.returncode == 2 and "no stage-1 checkpoint folder checkpoints/nope" in r.stderr


def test_the_walk_against_the_joints_names_a_missing_checkpoint_folder_and_writes_nothing(tmp_path):
    script = os.path.join(_HERE, "walk_vs_joints.sh")
    r = subprocess.run(["bash", script, str(tmp_path / "out"), str(tmp_path / "nope")], capture_output=True, text=True)
    assert r.returncode == 2 and f"no checkpoint folder {tmp_path / 'nope'}" in r.stderr
    assert not (tmp_path / "out").exists()
    r = subprocess.run(["bash", script, str(tmp_path / "out")], capture_output=True, text=True)
    assert r.returncode == 2 and "at least one checkpoint folder" in r.stderr
    (tmp_path / "empty").mkdir()  # a folder without the config.json whose randomized ranges give the mid-range joints
    r = subprocess.run(["bash", script, str(tmp_path / "out"), str(tmp_path / "empty")], capture_output=True, text=True)
    assert r.returncode == 2 and f"ranges in {tmp_path / 'empty'}/config.json" in r.stderr
    assert not (tmp_path / "out" / "walk_vs_joints.csv").exists()
    r = subprocess.run(["bash", script, str(tmp_path / "out"), str(tmp_path / "empty")], capture_output=True, text=True,
                       env={**os.environ, "JOINTS": "ideal shipped"})
    assert r.returncode == 2 and "JOINTS holds shipped, not ideal or mid_range" in r.stderr
    assert not (tmp_path / "out" / "walk_vs_joints.csv").exists()
