"""The push-margin tool (tools/experiments/push_margin.py): its ideal-joint MJCF and the margin it reads."""

import importlib.util
import os

import numpy as np
import pytest

_PATH = os.path.join(os.path.dirname(__file__), "..", "tools", "experiments", "push_margin.py")
_spec = importlib.util.spec_from_file_location("push_margin", _PATH)
push_margin = importlib.util.module_from_spec(_spec)
_spec.loader.exec_module(push_margin)
SHIPPED = os.path.join(os.path.dirname(__file__), "..", "scenes", "go2_mjcf", "go2.xml")


def test_ideal_joints_differ_from_the_shipped_mjcf_only_in_joint_damping_and_friction_loss(tmp_path):
    import mujoco

    shipped = mujoco.MjModel.from_xml_path(SHIPPED)
    ideal = mujoco.MjModel.from_xml_path(push_margin.ideal_joints_mjcf(SHIPPED, str(tmp_path / "ideal.xml")))
    assert shipped.dof_damping[6:].min() > 0 and shipped.dof_frictionloss[6:].min() > 0
    assert not ideal.dof_damping.any() and not ideal.dof_frictionloss.any()
    for field in ("dof_armature", "body_mass", "geom_friction", "geom_solimp", "jnt_range", "key_qpos"):
        np.testing.assert_array_equal(getattr(ideal, field), getattr(shipped, field), err_msg=field)
    assert (ideal.opt.cone, ideal.opt.impratio) == (shipped.opt.cone, shipped.opt.impratio)


def test_each_joint_variant_sets_only_what_its_label_says(tmp_path):
    import mujoco

    shipped = mujoco.MjModel.from_xml_path(SHIPPED)
    for label in (*push_margin.MJCFS, "damping 4", "damping 0.5"):
        set_damping, set_frictionloss = push_margin.joint_values(label)
        model = mujoco.MjModel.from_xml_path(push_margin.joints_mjcf(SHIPPED, str(tmp_path / "v.xml"), set_damping, set_frictionloss))
        damping, frictionloss = model.dof_damping[6:], model.dof_frictionloss[6:]
        np.testing.assert_array_equal(damping, shipped.dof_damping[6:] if set_damping is None else set_damping, err_msg=label)
        np.testing.assert_array_equal(frictionloss, shipped.dof_frictionloss[6:] if set_frictionloss is None else set_frictionloss,
                                      err_msg=label)
        np.testing.assert_array_equal(model.dof_damping[:6], shipped.dof_damping[:6], err_msg=label)  # the floating base
        np.testing.assert_array_equal(model.dof_armature, shipped.dof_armature, err_msg=label)
    assert push_margin.joint_values("damping 4") == (4.0, None)


def test_an_unknown_mjcf_label_is_refused_by_name(tmp_path, capsys):
    with pytest.raises(SystemExit):
        push_margin.main(["--mjcfs", "shipped,soft", str(tmp_path / "m.csv"), f"a={tmp_path}"])
    err = capsys.readouterr().err
    assert "--mjcfs takes labels of shipped, ideal joints, no damping, no friction loss, damping D" in err
    assert "got 'soft' in --mjcfs 'shipped,soft'" in err
    for bad in ("damping -1", "damping x", "damping nan", "damping", "dampng 2", ""):
        with pytest.raises(ValueError, match=f"got {bad!r}"):
            push_margin.joint_values(bad)


def test_tables_order_damping_labels_by_value_and_mark_what_a_policy_did_not_run(tmp_path):
    rows = [{"policy": p, "mjcf": m, "value": 0.0, "fell": 0}
            for p, m in (("a_s1", "damping 4"), ("a_s1", "shipped"), ("a_s1", "damping 0.5"), ("b_s1", "shipped"))]
    text = push_margin.tables(rows)
    assert text.index("margin, shipped") < text.index("margin, damping 0.5") < text.index("margin, damping 4")
    assert "| b_s1 | 0 (none) | 0/1 | - | - | - | - |" in text
    assert "| b (1) | 0.0 ± 0.0 of 1 (0) | 0 | - | - | - | - |" in text


def test_the_margin_is_the_largest_push_below_the_first_fall():
    rows = [{"value": v, "fell": f} for v, f in ((40.0, "1"), (0.0, "0"), (20.0, "0"), (60.0, "0"), (80.0, "1"))]
    assert push_margin.margin(rows) == 20.0  # 60 N held, but 40 N did not: the margin stops at the first fall
    assert push_margin.margin([{"value": 0.0, "fell": "1"}]) == 0.0
    assert push_margin.margin([{"value": v, "fell": "0"} for v in (0.0, 50.0, 100.0)]) == 100.0


def test_with_several_trials_per_push_one_fall_ends_the_margin_whatever_the_row_order():
    """Trials at one push come from different starts and sides: one fall among them is a fall at that push."""
    rows = [{"value": v, "fell": f} for v, f in ((20.0, "0"), (40.0, "0"), (40.0, "1"), (40.0, "0"), (20.0, "0"), (60.0, "0"))]
    assert push_margin.falls_per_push(rows) == {20.0: (0, 2), 40.0: (1, 3), 60.0: (0, 1)}
    assert push_margin.margin(rows) == 20.0
    assert push_margin.margin(rows[::-1]) == 20.0


def test_a_bad_policy_argument_is_refused_by_name_before_any_rollout(tmp_path, capsys):
    out = str(tmp_path / "margin.csv")
    for spec in ("nosign", f"two={tmp_path},{tmp_path}", f"gone={tmp_path / 'missing_run'}"):
        assert push_margin.main([out, spec]) == 2
        assert f"expected NAME=RUN with an existing run folder or checkpoint, got {spec!r}" in capsys.readouterr().err
    assert not os.path.exists(out)
    with pytest.raises(SystemExit):
        push_margin.main(["--trials", "5", out, f"a={tmp_path}"])
    assert "--trials must be 1..4, got 5" in capsys.readouterr().err
    assert not os.path.exists(out)


def test_tables_give_each_arm_the_mean_and_std_of_its_seeds_falls(tmp_path, capsys):
    def trials(policy, falls_shipped, falls_ideal):
        rows = []
        for mjcf, falls in (("shipped", falls_shipped), ("ideal joints", falls_ideal)):
            for k, value in enumerate((0.0, 20.0, 40.0, 60.0)):
                rows += [{"policy": policy, "mjcf": mjcf, "value": value, "fell": int(k >= 4 - falls)}]
        return rows

    rows = trials("jt_s1", 1, 0) + trials("jt_s2", 3, 1) + trials("base", 0, 0)
    text = push_margin.tables(rows)
    assert "| jt_s2 | 0 (20, 40, 60) | 3/4 | 40 (60) | 1/4 |" in text  # one trial per push: no counts
    assert "| jt (2) | 2.0 ± 1.0 of 4 (1, 3) | 40, 0 | 0.5 ± 0.5 of 4 (0, 1) | 60, 40 |" in text
    assert "| base (" not in text  # no seed in its name: not an arm
    from hfplp_newton.evaluation.common import save_csv

    path = save_csv(str(tmp_path / "trials.csv"), rows)
    assert push_margin.main(["--from-csv", path]) == 0 and text in capsys.readouterr().out
    assert push_margin.main(["--from-csv", str(tmp_path / "none.csv")]) == 2
