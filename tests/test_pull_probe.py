"""tools/experiments/pull_probe.py: Fig. 6's pull trial split by phase and axis."""

import numpy as np
import pytest

from .conftest import assert_one_error_line, load_experiment

pull_probe = load_experiment("pull_probe")


def test_each_half_reports_its_own_velocity_errors_and_ignores_steps_after_a_fall():
    steps, envs = 10, 2
    command = np.zeros((steps, envs, 3))
    command[:5, :, 0] = 1.0  # v_x first
    command[5:, :, 1] = 1.0  # then v_y
    velocity = np.zeros((steps, envs, 3))
    velocity[:5, :, 0], velocity[:5, :, 1] = 0.8, -0.3  # short of v_x and drifting with the pull
    velocity[5:, :, 1] = 0.5  # half of v_y against it
    velocity[8:, 1, :] = 9.0  # env 1 after its fall: left out
    alive = np.ones((steps, envs), dtype=bool)
    alive[8:, 1] = False
    estimate = np.zeros((steps, envs, 3))
    estimate[..., 1] = -20.0
    first, second = pull_probe.phase_rows("HFPLP-DAAC", command, velocity, alive, estimate, 40.0)
    assert first["phase"] == "v_x = 1 m/s" and second["phase"] == "v_y = 1 m/s"
    assert (first["v_x_mps"], first["v_y_mps"], first["err_x_mps"], first["err_y_mps"]) == (0.8, -0.3, 0.2, 0.3)
    assert first["ate_mps"] == pytest.approx(np.hypot(0.2, 0.3), abs=1e-3)
    assert (second["v_y_mps"], second["err_y_mps"], second["err_x_mps"]) == (0.5, 0.5, 0.0)
    assert second["alive_share"] == 0.8 and first["do_f_y_n"] == -20.0 and first["applied_f_y_n"] == -40.0
    # the torque-limit shares per half: counts are running totals, so each half starts from the count before it
    names = [f"{leg}_{part}_joint" for leg in ("FL", "FR", "RL", "RR") for part in ("hip", "thigh", "calf")]
    per_step = np.zeros((steps, envs, 12), dtype=np.int64)
    per_step[5:, :, 2] = 4  # FL calf at the limit in every substep of the second half
    counts = 100 + np.cumsum(per_step, axis=0)
    first, second = pull_probe.phase_rows("HFPLP-DAAC", command, velocity, alive, estimate, 40.0,
                                          (counts, np.full((envs, 12), 100), names, 4))
    assert (first["at_limit_calf"], first["at_limit_hip"]) == (0.0, 0.0)
    assert second["at_limit_calf"] == 0.25 and second["at_limit_thigh"] == 0.0  # one calf of four, over the alive steps
    # a pull that starts with the second half (--pull-from 5 of 10 s): each half reports the force it had
    late = np.where(np.arange(steps) >= 5, 40.0, 0.0)
    first, second = pull_probe.phase_rows("HFPLP-DAAC", command, velocity, alive, estimate, late)
    assert (first["applied_f_y_n"], second["applied_f_y_n"]) == (0.0, -40.0)
    # per second (dt 0.5: two steps a second), over the envs still up; the seconds after both fell are left out
    per_s = pull_probe.second_rows("HFPLP-DAAC", velocity, alive, estimate, 0.5)
    assert [r["second"] for r in per_s] == [0, 1, 2, 3, 4] and per_s[0]["v_y_mps"] == -0.3
    assert per_s[4]["v_y_mps"] == 0.5 and per_s[4]["do_f_y_n"] == -20.0  # env 1 is down at steps 8-9: env 0 alone
    gone = alive.copy()
    gone[6:] = False
    assert len(pull_probe.second_rows("HFPLP-DAAC", velocity, gone, estimate, 0.5)) == 3
    # at rest (--stand: a zero command) both halves are named so
    still = pull_probe.phase_rows("HFPLP-DAAC", np.zeros_like(command), velocity, alive, estimate, 40.0)
    assert [r["phase"] for r in still] == ["stand", "stand"] and still[1]["err_y_mps"] == 0.5
    nan = np.full_like(estimate, np.nan)  # a variant without a DO
    assert np.isnan(pull_probe.phase_rows("HFPLP-FT", command, velocity, alive, nan, 40.0)[0]["do_f_y_n"])


def test_a_bad_name_or_trial_count_gets_one_error_naming_it(capsys):
    assert pull_probe.main(["out.csv", "HFPLP-XL=x"]) == 2
    assert_one_error_line(capsys, "pull_probe", "'HFPLP-XL=x'")
    assert pull_probe.main(["out.csv", "HFPLP=x", "--trials", "0"]) == 2
    assert_one_error_line(capsys, "pull_probe", "got 0")
    assert pull_probe.main(["out.csv", "HFPLP=x", "--pull-from", "10"]) == 2
    assert_one_error_line(capsys, "pull_probe", "got 10.0")
