"""Every experiment of the paper runs end to end on CPU with tiny policies and writes its files."""

import csv
import os

import numpy as np
import pytest
import torch

from hfplp_newton.evaluation.analysis import knn_accuracy, tsne
from hfplp_newton.evaluation.impact import swing_time
from hfplp_newton.tools.eval import SCENARIOS
from hfplp_newton.tools.eval import main as eval_main

CHECKPOINTS = os.path.join(os.path.dirname(__file__), "..", "checkpoints")


def test_all_scenarios_write_csv_png_and_report(tiny_variants, tmp_path):
    argv = ["--device", "cpu", "--trials", "1", "--time-scale", "0.03", "--out", str(tmp_path)]
    for name, path in tiny_variants.items():
        argv += ["--policy", f"{name}={path}"]
    assert eval_main(argv) == 0
    files = os.listdir(tmp_path)
    for stem in ("joint_tracking", "disturbance_adaptation", "ablation_ate", "actuator_mismatch", "payload_sweep",
                 "impact", "tsne", "terrain_traversal", "evaluation_return", "random_forces"):
        assert f"{stem}.csv" in files, stem
        assert any(f.startswith(stem) and f.endswith(".png") for f in files), stem
    import csv

    with open(tmp_path / "payload_sweep.csv") as f:
        payload_rows = list(csv.DictReader(f))
    for row in payload_rows:
        for group in ("hip", "thigh", "calf"):
            assert 0.0 <= float(row[f"at_limit_{group}"]) <= 1.0
    with open(tmp_path / "evaluation_return.csv") as f:
        episodes = list(csv.DictReader(f))
    assert len(episodes) == 8 * len(tiny_variants)  # 8 episodes per trial, one trial
    # every variant ran on the same commands, drawn within the task's ranges
    for k in range(8):
        same = {(r["command_x"], r["command_y"], r["command_yaw"]) for r in episodes if int(r["episode"]) == k}
        assert len(same) == 1
        assert all(-1.0 <= float(v) <= 1.0 for v in same.pop())
    report = (tmp_path / "report.md").read_text()
    assert report.count("\n## ") == len(SCENARIOS) + 1  # metrics section + one per experiment
    for f in files:
        if f.endswith(".png"):
            assert f"]({f})" in report
    # the saved per-scenario results rebuild the same report
    (tmp_path / "report.md").unlink()
    assert eval_main(["--report-only", "--out", str(tmp_path)]) == 0
    rebuilt = (tmp_path / "report.md").read_text()
    assert rebuilt.split("\n", 3)[3] == report.split("\n", 3)[3]  # equal past the generation date line
    # and so do they after the folder moved (e.g. committed under docs/)
    moved = tmp_path.parent / (tmp_path.name + "_moved")
    os.rename(tmp_path, moved)
    assert eval_main(["--report-only", "--out", str(moved)]) == 0
    assert (moved / "report.md").read_text().split("\n", 3)[3] == report.split("\n", 3)[3]


def test_seed_tables_join_row_by_row_as_mean_and_std():
    from hfplp_newton.evaluation.report import markdown_table
    from hfplp_newton.evaluation.seeds import join_seed_tables, seed_rows

    nan = float("nan")
    s1 = [{"variant": "A", "payload_kg": 2.5, "success_rate": 1.0, "ate_mean_mps": 0.2, "fell": False},
          {"variant": "A", "payload_kg": 5.0, "success_rate": 0.0, "ate_mean_mps": nan, "fell": True}]
    s2 = [{"variant": "A", "payload_kg": 2.5, "success_rate": 0.5, "ate_mean_mps": 0.4, "fell": True},
          {"variant": "A", "payload_kg": 5.0, "success_rate": 0.0, "ate_mean_mps": 0.3, "fell": True}]
    joined = join_seed_tables([s1, s2])
    assert joined[0] == {"variant": "A", "payload_kg": 2.5, "success_rate": 0.75, "success_rate_seed_std": 0.25,
                         "ate_mean_mps": 0.3, "ate_mean_mps_seed_std": 0.1, "fell": 0.5, "fell_seed_std": 0.5}
    # equal in both seeds: kept as is; a NaN (all trials fell) is left out of the mean
    assert joined[1] == {"variant": "A", "payload_kg": 5.0, "success_rate": 0.0, "ate_mean_mps": 0.3,
                         "ate_mean_mps_seed_std": 0.0, "fell": True}
    assert "| 0.750 ± 0.250 |" in markdown_table(joined) and "seed_std" not in markdown_table(joined)
    assert [r["seed"] for r in seed_rows([s1, s2])] == [1, 1, 2, 2]
    with pytest.raises(ValueError, match="other rows"):
        join_seed_tables([s1, s2[:1]])
    with pytest.raises(ValueError, match="not a number"):
        join_seed_tables([s1, [{**s2[0], "variant": "B"}, s2[1]]])


def test_seed_mean_std_reads_strings_and_keeps_a_missing_seed_visible():
    from hfplp_newton.evaluation.seeds import seed_mean_std

    rows = [{"rms": "0.2", "share": "0.4"}, {"rms": 0.4, "share": "nan"}]  # a CSV row and a computed one
    out = seed_mean_std(rows, ["rms", "share"])
    assert out["rms_mean"] == pytest.approx(0.3) and out["rms_std"] == pytest.approx(0.1)
    assert np.isnan(out["share_mean"]) and np.isnan(out["share_std"])  # unlike join_seed_tables, NaN is not dropped


def test_eval_over_training_seeds_writes_each_seed_and_the_joined_report(tiny_variants, tmp_path):
    import csv

    from hfplp_newton.tools.train import parse_args, train

    from .conftest import TINY_TRAIN

    second, _ = train(parse_args(["--task", "hfplp", "--seed", "2", "--logdir", str(tmp_path / "logs"), *TINY_TRAIN]))
    first = tiny_variants["HFPLP-FT"]
    out = tmp_path / "eval"
    argv = ["--device", "cpu", "--trials", "1", "--time-scale", "0.03", "--out", str(out), "--scenario", "payload",
            "--policy", f"HFPLP-FT={first},{second['run_dir']}"]
    assert eval_main(argv) == 0
    assert (out / "seed_1" / "payload_sweep.csv").is_file() and (out / "seed_2" / "payload_sweep.csv").is_file()
    with open(out / "payload_seeds.csv") as f:
        rows = list(csv.DictReader(f))
    assert [r["seed"] for r in rows] == ["1"] * 9 + ["2"] * 9
    report = (out / "report.md").read_text()
    assert "mean ± std over 2 training seeds" in report and f"{first},{second['run_dir']}" in report
    # a variant with fewer seeds than another (but more than one) is refused before anything runs
    two = f"HFPLP-FT={first},{second['run_dir']}"
    bad = argv[:-1] + [f"{two},{first}", "--policy", f"DreamWaQ-FT={tiny_variants['DreamWaQ-FT']},{first}"]
    assert eval_main(bad) == 2
    from hfplp_newton.evaluation.common import Experiment
    from hfplp_newton.evaluation.seeds import per_seed_experiments

    # a variant trained once (a stage-1 base) takes part in every seed's experiment
    runs = per_seed_experiments(Experiment({}, str(out)), {"HFPLP-FT": ["a", "b"], "HFPLP": ["base"]})
    assert [r.policies for r in runs] == [{"HFPLP-FT": "a", "HFPLP": "base"}, {"HFPLP-FT": "b", "HFPLP": "base"}]


def test_report_says_which_variants_have_fewer_seeds():
    from hfplp_newton.evaluation.report import _policy_lines

    same = _policy_lines({"HFPLP-FT": "a,b", "HFPLP-DAAC": "c,d"})
    assert same == ["- **HFPLP-FT**: `a,b`", "- **HFPLP-DAAC**: `c,d`"]
    mixed = _policy_lines({"HFPLP-FT": "a", "HFPLP-DAAC": "c,d"})
    assert mixed[0] == "- **HFPLP-FT** (1 training seed; the same checkpoint in every seed's experiment): `a`"
    assert mixed[1] == "- **HFPLP-DAAC** (2 training seeds): `c,d`"


def test_eval_rejects_unknown_variant_and_missing_checkpoint(capsys):
    assert eval_main(["--policy", "HFPLP-XL=x"]) == 2
    assert "unknown variant 'HFPLP-XL'" in capsys.readouterr().err
    assert eval_main(["--policy", "HFPLP-DAAC=no/such/run"]) == 2
    assert "checkpoint not found" in capsys.readouterr().err


def test_torque_limit_shares_count_substeps_of_each_group_before_a_fall():
    from hfplp_newton.evaluation.common import torque_limit_shares

    names = [f"{leg}_{part}_joint" for leg in ("FL", "FR", "RL", "RR") for part in ("hip", "thigh", "calf")]
    steps, envs, decimation = 4, 2, 4
    per_step = np.zeros((steps, envs, 12), dtype=np.int64)
    per_step[:, 0, 2] = 4  # env 0: FL calf at the limit in every substep
    per_step[:, 0, 1] = 1  # and FL thigh in one substep of four
    per_step[2:, 1, :] = 4  # env 1: every joint saturated, but only after its fall at step 2
    start = np.full((envs, 12), 7)
    counts = start + np.cumsum(per_step, axis=0)
    alive = np.array([[True, True], [True, True], [True, False], [True, False]])
    both = torque_limit_shares(counts, start, alive, names, decimation)
    # 6 alive env-steps x 4 calf joints x 4 substeps = 96 calf joint-substeps, 16 of them clamped
    assert both == {"at_limit_hip": 0.0, "at_limit_thigh": round(4 / 96, 4), "at_limit_calf": round(16 / 96, 4)}
    only_0 = torque_limit_shares(counts, start, alive, names, decimation, slice(0, 1))
    assert only_0["at_limit_calf"] == 0.25
    dead = torque_limit_shares(counts, start, np.zeros_like(alive), names, decimation)
    assert all(np.isnan(v) for v in dead.values())


def test_tsne_separates_clusters():
    rng = np.random.default_rng(0)
    centres = rng.normal(size=(4, 12)) * 5.0
    x = np.concatenate([c + rng.normal(size=(40, 12)) for c in centres])
    labels = np.repeat(np.arange(4), 40)
    emb = tsne(x, perplexity=15.0, iterations=300)
    assert emb.shape == (160, 2)
    assert knn_accuracy(emb, labels) > 0.95
    assert knn_accuracy(rng.normal(size=(160, 2)), labels) < 0.5  # random points are not separable


def test_swing_time_matches_small_angle_limit():
    # a quarter period pi/2 sqrt(L/g) for small swings, longer for large ones
    assert swing_time(0.01) == pytest.approx(np.pi / 2 * np.sqrt(1.0 / 9.81), rel=1e-3)
    assert swing_time(np.radians(60)) > swing_time(0.01) * 1.05


def test_learning_curves_mean_and_std(tmp_path):
    from hfplp_newton.io import atomic_write_text
    from hfplp_newton.tools.curves import learning_curves
    from hfplp_newton.tools.curves import main as curves_main

    header = "iteration,wall_time_s,steps_per_s,mean_reward,mean_episode_length,terrain_level,vel_tracking_error,fall_rate\n"
    runs = []
    for seed, rewards in enumerate(([1.0, 2.0, 3.0], [3.0, 4.0, 5.0, 6.0])):
        run = tmp_path / f"run{seed}"
        atomic_write_text(run / "progress.csv", header + "".join(f"{i},{30 * i},0,{r},,,,\n" for i, r in enumerate(rewards)))
        runs.append(str(run))
    c = learning_curves({"A": runs})["A"]
    np.testing.assert_allclose(c["mean"], [2.0, 3.0, 4.0])  # up to the shortest run
    np.testing.assert_allclose(c["std"], [1.0, 1.0, 1.0])
    assert curves_main(["--group", f"A={runs[0]},{runs[1]}", "--out", str(tmp_path / "lc")]) == 0
    assert (tmp_path / "lc.png").is_file() and (tmp_path / "lc.csv").is_file()
    # against wall time (runs of other env counts): the CSV keeps each iteration's mean wall time over the runs
    assert curves_main(["--group", f"A={runs[0]},{runs[1]}", "--x-axis", "minutes", "--out", str(tmp_path / "lw")]) == 0
    with open(tmp_path / "lw.csv") as f:
        assert [float(r["wall_time_s"]) for r in csv.DictReader(f)] == [0.0, 30.0, 60.0]
    assert curves_main(["--group", f"A={tmp_path / 'none'}"]) == 2
    # a progress file given itself (a device call brings them back renamed) reads as its run folder
    renamed = tmp_path / "ab_tf32_s1_progress.csv"
    renamed.write_text((tmp_path / "run1" / "progress.csv").read_text())
    np.testing.assert_allclose(learning_curves({"A": [str(renamed)]})["A"]["mean"], [3.0, 4.0, 5.0, 6.0])
    assert curves_main(["--group", f"A={tmp_path / 'missing_progress.csv'}"]) == 2


def test_plateau_is_where_the_smoothed_curve_reaches_most_of_its_final_level():
    from hfplp_newton.tools.curves import plateau_iteration

    step = np.where(np.arange(100) < 30, 0.0, 10.0)
    # a 10-iteration mean reaches 95 % of the step only once all ten samples are past it
    assert plateau_iteration(step, window=10) == 39
    assert plateau_iteration(step - 15.0, window=10) == 39  # measured from the start, sign-free
    i = np.arange(400)
    tau = 50.0
    curve = 1.0 - np.exp(-i / tau)  # window 1: 1 - exp(-i/tau) >= 0.95 (1 - exp(-399/tau))
    expected = int(np.ceil(-tau * np.log(1.0 - 0.95 * (1.0 - np.exp(-399 / tau)))))
    assert plateau_iteration(curve, window=1) == expected
    with pytest.raises(ValueError, match="no higher than it starts"):
        plateau_iteration(np.ones(50), window=10)
    with pytest.raises(ValueError, match="still rising"):
        plateau_iteration(np.arange(100.0), window=10)  # a ramp has no plateau
    with pytest.raises(ValueError, match="window=20"):
        plateau_iteration(np.arange(5.0))


def test_plateau_skips_iterations_left_out():
    from hfplp_newton.tools.curves import plateau_iteration

    step = np.where(np.arange(200) < 30, 0.0, 10.0)
    gapped = step.copy()
    gapped[100:150] = np.nan  # longer than the window: those windows hold the level before the gap
    assert plateau_iteration(gapped, window=10) == plateau_iteration(step, window=10) == 39
    dipped = step.copy()
    dipped[100:150] = 0.0  # the same gap as logged values would be a fall, found as one
    with pytest.raises(ValueError):
        plateau_iteration(dipped[:160], window=10)
    with pytest.raises(ValueError, match="no values"):
        plateau_iteration(np.full(30, np.nan), window=10)


def test_learning_curves_leave_out_episodes_cut_by_a_resume(tmp_path):
    from hfplp_newton.io import atomic_write_text
    from hfplp_newton.tools.curves import learning_curves

    header = "iteration,wall_time_s,mean_reward,fall_rate,partial_episodes,reward_smoothness\n"
    rows = [(0, 5.0, 0.1, 0), (1, 0.2, 0.2, 1), (2, 5.5, 0.3, 0)]
    atomic_write_text(tmp_path / "progress.csv",
                      header + "".join(f"{i},0,{r},{f},{p},{-r}\n" for i, r, f, p in rows))
    reward = learning_curves({"A": [str(tmp_path)]})["A"]["mean"]
    np.testing.assert_array_equal(np.isnan(reward), [False, True, False])
    np.testing.assert_allclose(learning_curves({"A": [str(tmp_path)]}, "fall_rate")["A"]["mean"], [0.1, 0.2, 0.3])
    # a reward term's column is an episode average too; a term the run never logged is an error, not NaN
    term = learning_curves({"A": [str(tmp_path)]}, "reward_smoothness")["A"]["mean"]
    np.testing.assert_array_equal(np.isnan(term), [False, True, False])
    np.testing.assert_array_equal(term[[0, 2]], [-5.0, -5.5])
    with pytest.raises(ValueError, match="reward_feet_air_time"):
        learning_curves({"A": [str(tmp_path)]}, "reward_feet_air_time")


def test_plateau_refuses_a_slow_climb_and_a_decline_after_an_early_peak():
    from hfplp_newton.tools.curves import plateau_iteration

    i = np.arange(400)
    # tau = 150: the last quarter still adds exp(-2) - exp(-399/150) = 6.5 % of the rise (1 - exp(-399/150))
    with pytest.raises(ValueError, match=r"still rising: its last 100 iterations changed it by \+7% of its rise"):
        plateau_iteration(1.0 - np.exp(-i / 150.0), window=1)
    looser = int(np.ceil(-150.0 * np.log(1.0 - 0.9 * (1.0 - np.exp(-399 / 150.0)))))  # 10 % allowed: accepted
    assert plateau_iteration(1.0 - np.exp(-i / 150.0), window=1, fraction=0.9) == looser
    peak = np.minimum(i / 30.0, 1.0) - np.clip((i - 30) / 400.0, 0.0, None)  # up to 1 at 30, then down
    with pytest.raises(ValueError, match="falling"):
        plateau_iteration(peak, window=1)


def test_plateau_from_an_iteration_leaves_out_a_curriculum_ramp():
    from hfplp_newton.tools.curves import plateau_iteration

    i = np.arange(600)
    # stage 2's shape: an early peak while the forces ramp in (to 200), then a new climb to a level of 5
    ramp = np.where(i < 200, 10.0 * np.exp(-((i - 40) / 60.0) ** 2), 0.0)
    climb = np.where(i >= 200, 2.0 + 3.0 * (1.0 - np.exp(-(i - 200) / 40.0)), 0.0)
    curve = ramp + climb
    with pytest.raises(ValueError, match="no higher than it starts"):  # from 0: the early peak is above the end
        plateau_iteration(curve, window=1)
    # from 200 on: rise 3 (1 - exp(-399/40)); 95 % of it at 200 + ceil(-40 ln(1 - 0.95 (1 - exp(-399/40))))
    expected = 200 + int(np.ceil(-40.0 * np.log(1.0 - 0.95 * (1.0 - np.exp(-399 / 40.0)))))
    assert plateau_iteration(curve, window=1, start=200) == expected
    assert plateau_iteration(climb, window=1, start=0) == plateau_iteration(climb, window=1)
    with pytest.raises(ValueError, match="start must be in"):
        plateau_iteration(curve, window=1, start=600)


def test_joint_plateau_waits_for_the_last_curve_to_level_off_rising_or_falling(tmp_path, capsys):
    from hfplp_newton.io import atomic_write_text
    from hfplp_newton.tools.curves import joint_plateau, main as curves_main, plateau_iteration

    i = np.arange(800)
    # a terrain curriculum's shape: the level climbs (tau 60) while the reward falls to a lower level (tau 150)
    level = 1.0 + (1.0 - np.exp(-i / 60.0))
    reward = 8.0 + 4.0 * np.exp(-i / 150.0)
    with pytest.raises(ValueError, match="no higher than it starts"):
        plateau_iteration(reward, window=1)  # the rule for a rising curve refuses the fall
    fall = int(np.ceil(-150.0 * np.log(1.0 - 0.95 * (1.0 - np.exp(-799 / 150.0)))))
    assert plateau_iteration(reward, window=1, either_way=True) == fall
    rise = plateau_iteration(level, window=1)
    assert rise < fall
    assert joint_plateau({"mean_reward": reward, "terrain_level": level}, window=1) == (
        fall, {"mean_reward": fall, "terrain_level": rise})
    # a reward still falling over the run's last quarter holds the joint plateau back, named
    with pytest.raises(ValueError, match=r"mean_reward: still falling: its last 150 iterations changed it by -"):
        joint_plateau({"mean_reward": 8.0 + 4.0 * np.exp(-i[:600] / 300.0), "terrain_level": level[:600]}, window=1)
    with pytest.raises(ValueError, match="ends where it starts"):
        plateau_iteration(np.ones(50), window=10, either_way=True)
    with pytest.raises(ValueError, match="no curves"):
        joint_plateau({})
    # the CLI judges the two columns of a progress.csv together and marks the later plateau
    run = tmp_path / "run"
    run.mkdir()
    atomic_write_text(run / "progress.csv", "iteration,wall_time_s,mean_reward,terrain_level\n"
                      + "".join(f"{k},{k * 0.5},{r},{t}\n" for k, r, t in zip(i, reward, level, strict=True)))
    assert curves_main(["--group", f"A={run}", "--plateau-with", "terrain_level", "--plateau-window", "1",
                        "--out", str(tmp_path / "c")]) == 0
    out = capsys.readouterr().out
    assert f"plateau at iteration {fall}, " in out and f"mean_reward from {fall}, terrain_level from {rise})" in out
    assert curves_main(["--group", f"A={run}", "--plateau-with", "no_such_column", "--out", str(tmp_path / "c")]) == 2
    assert curves_main(["--group", f"A={run}", "--plateau-from", "later", "--out", str(tmp_path / "c")]) == 2
    # 'ramp': judged from the force ramp's end, read from the run's disturbance_scale column (400 at 12 steps)
    ramped = tmp_path / "ramped"
    ramped.mkdir()
    scale = np.minimum(i / 400.0, 1.0)
    quick = 8.0 + 4.0 * np.exp(-i / 80.0)  # a reward that has settled by the run's last quarter from 400 on
    atomic_write_text(ramped / "progress.csv", "iteration,wall_time_s,mean_reward,terrain_level,disturbance_scale\n"
                      + "".join(f"{k},{k * 0.5},{r},{t},{d}\n" for k, r, t, d in zip(i, quick, level, scale, strict=True)))
    assert curves_main(["--group", f"A={ramped}", "--plateau-with", "terrain_level", "--plateau-window", "1",
                        "--plateau-from", "ramp", "--out", str(tmp_path / "c")]) == 0
    late = joint_plateau({"mean_reward": quick, "terrain_level": level}, window=1, start=400)[0]
    out = capsys.readouterr().out
    assert f"plateau at iteration {late}, " in out and "(judged from iteration 400))" in out
    # a run whose ramp has not ended has nothing to judge yet
    atomic_write_text(ramped / "progress.csv", "iteration,wall_time_s,mean_reward,disturbance_scale\n0,0,1,0.1\n1,1,2,0.2\n")
    assert curves_main(["--group", f"A={ramped}", "--plateau", "--plateau-from", "ramp", "--out", str(tmp_path / "c")]) == 2
    assert "force ramp has not ended" in capsys.readouterr().err


def test_heading_hold_steers_back_the_short_way_and_saturates():
    import math

    import torch

    from hfplp_newton.evaluation.rollout import heading_hold_yaw_rate

    yaw = torch.tensor([0.1, -0.1, math.pi - 0.1, 0.0, 0.0])
    target = torch.tensor([0.0, 0.0, -math.pi + 0.1, 3.0, -3.0])
    rate = heading_hold_yaw_rate(yaw, target)
    torch.testing.assert_close(rate[:3], torch.tensor([-0.05, 0.05, 0.1]), atol=1e-5, rtol=0)  # across +-pi: the short way
    assert rate[3].item() == 1.0 and rate[4].item() == -1.0  # clipped to 1 rad/s


def test_impact_counts_no_hit_for_a_free_swing(tiny_variants, tmp_path, monkeypatch):
    """Released at once, 3 m before the robot reaches the hinge, the bob swings freely: no energy is lost
    (it reaches the mirrored angle on the far side) and no trial counts as struck."""
    import csv

    from hfplp_newton.evaluation import impact as impact_module
    from hfplp_newton.evaluation.common import Experiment

    monkeypatch.setattr(impact_module, "HINGE_X", -10.0)
    exp = Experiment({"DreamWaQ-FT": tiny_variants["DreamWaQ-FT"]}, str(tmp_path), trials=1, time_scale=0.4)
    result = impact_module.impact(exp)
    assert [row["weight_kg"] for row in result["table"]] == [0.0, *impact_module.WEIGHTS]
    assert [row["hit_rate"] for row in result["table"]] == [0.0] * (len(impact_module.WEIGHTS) + 1)
    assert all(row["struck_success_rate"] != row["struck_success_rate"] for row in result["table"])  # NaN: none struck
    rows = list(csv.DictReader(open(result["csv"][0])))
    for r in rows:
        # the reference block's bob is never released, so its first swing never starts
        expected = 0.0 if float(r["weight_kg"]) == 0.0 else -impact_module.HOLD_ANGLE
        assert abs(float(r["swing_min_rad"]) - expected) < 0.05


def test_impact_a_struck_robot_that_keeps_walking_succeeds(tmp_path, monkeypatch):
    """The committed rough-terrain HFPLP walks through a 5 kg strike on its side: every trial is struck
    and none is a fall, although the bob touches the robot (a strike is a disturbance, not a fall)."""
    from hfplp_newton.evaluation import impact as impact_module
    from hfplp_newton.evaluation.common import Experiment

    monkeypatch.setattr(impact_module, "WEIGHTS", (5.0,))
    exp = Experiment({"HFPLP": os.path.join(CHECKPOINTS, "hfplp_rough_dist")}, str(tmp_path), trials=1)
    reference, struck = impact_module.impact(exp)["table"]
    assert struck["hit_rate"] == 1.0
    assert struck["struck_success_rate"] == 1.0 and struck["success_rate"] == 1.0
    assert struck["ld_minus_drift_m"] == pytest.approx(struck["ld_mean_m"] - reference["ld_mean_m"], abs=1.5e-3)  # of unrounded LDs


def test_evaluation_return_is_deterministic_and_counts_each_episode_once(tiny_variants, tmp_path):
    from hfplp_newton.evaluation.common import Experiment
    from hfplp_newton.evaluation.returns import evaluation_return

    exp = Experiment({"HFPLP-DAAC": tiny_variants["HFPLP-DAAC"]}, str(tmp_path), trials=1, time_scale=0.02)
    first, second = evaluation_return(exp)["table"], evaluation_return(exp)["table"]
    assert first == second  # the policy mean, one seed, fixed commands: a rerun gives the same numbers
    row = first[0]
    assert row["episodes"] == 8 and 0.0 < row["episode_length_s"] <= 20 * 0.02 + 1e-6
    assert np.isfinite(row["return"]) and 0.0 <= row["fall_rate"] <= 1.0
    assert row["hfplp_daac_lead"] == 0.0 and row["hfplp_daac_lead_se"] == 0.0  # the reference against itself


def test_the_paired_lead_takes_out_what_the_episodes_share():
    from hfplp_newton.evaluation.returns import paired_lead

    shared = np.array([2.0, 20.0, 8.0, 14.0])  # the episodes' own spread, far larger than the lead
    lead, se = paired_lead(shared + np.array([1.0, 1.2, 0.8, 1.0]), shared)
    assert lead == pytest.approx(1.0) and se == pytest.approx(np.std([0.0, 0.2, -0.2, 0.0], ddof=1) / 2)
    assert all(np.isnan(paired_lead(np.array([1.0]), np.array([0.0]))))


def test_random_forces_scenario_disturbs_every_trial_within_the_scaled_paper_range(tiny_hfplp_run, tmp_path):
    from hfplp_newton.evaluation.common import Experiment
    from hfplp_newton.evaluation.random_forces import PAPER_FORCES

    exp = Experiment({"HFPLP": tiny_hfplp_run}, str(tmp_path))
    # short holds (the first force comes after a calm of up to one hold) so that a few steps see several draws
    ev = exp.load("HFPLP", 6, extra=[*PAPER_FORCES, "env.disturbance.duration_s=[0.04, 0.1]"])
    dist = ev.base.sim.disturbance
    assert dist.active
    for scale in (0.5, 1.5):  # above 1 too: the scenario probes beyond the training range
        dist.force_scale.fill_(scale)
        obs = ev.env.reset()
        seen = []
        with torch.inference_mode():
            for _ in range(15):
                obs, *_ = ev.env.step(ev.act(obs))
                seen.append(dist.force_ext.clone())
        f = torch.stack(seen)
        assert bool(dist.disturbed.all())  # disturbed_fraction 1: no undisturbed trial dilutes the success rate
        assert (f.norm(dim=-1) > 0).any(dim=0).all()  # every trial met a force
        lim = torch.tensor([100.0, 100.0, 200.0]) * scale
        assert (f[..., :2].abs() <= lim[:2] + 1e-4).all() and (f[..., 2] <= 1e-4).all() and (f[..., 2] >= -lim[2] - 1e-4).all()
        # at 1.5 the draws reach beyond the training range itself: the multiplier is in effect
        assert scale < 1.0 or float(f[..., :2].abs().max()) > 100.0
