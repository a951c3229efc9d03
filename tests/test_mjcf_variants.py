"""The MJCF variants of the sim2sim tools (tools/experiments/mjcf_variants.py): each label changes what it says,
and only that."""

import os

import numpy as np
import pytest

from .conftest import load_experiment

mjcf_variants = load_experiment("mjcf_variants")
SHIPPED = os.path.join(os.path.dirname(__file__), "..", "scenes", "go2_mjcf", "go2.xml")
UNCHANGED = ("dof_armature", "body_mass", "body_inertia", "jnt_range", "key_qpos", "geom_size", "geom_solref")


def _load(label, tmp_path):
    import mujoco

    return mujoco.MjModel.from_xml_path(mjcf_variants.variant_mjcf(SHIPPED, str(tmp_path / "v.xml"), label))


def test_each_label_changes_only_what_it_names(tmp_path):
    import mujoco

    shipped = mujoco.MjModel.from_xml_path(SHIPPED)
    feet = shipped.geom_condim == 6
    assert feet.sum() == 4 and shipped.dof_damping[6:].min() > 0 and shipped.dof_frictionloss[6:].min() > 0
    assert shipped.opt.cone == mujoco.mjtCone.mjCONE_ELLIPTIC and shipped.opt.impratio == 100
    for label in (*mjcf_variants.CHANGES, "damping 4", "damping 0.5", "no damping+scene feet", "scene cone+damping 3"):
        changes = mjcf_variants.changes_of(label)
        model = _load(label, tmp_path)
        np.testing.assert_array_equal(model.dof_damping[6:], changes.get("damping", shipped.dof_damping[6:]), err_msg=label)
        np.testing.assert_array_equal(model.dof_frictionloss[6:], changes.get("frictionloss", shipped.dof_frictionloss[6:]),
                                      err_msg=label)
        np.testing.assert_array_equal(model.dof_damping[:6], shipped.dof_damping[:6], err_msg=label)  # the floating base
        for field in UNCHANGED:
            np.testing.assert_array_equal(getattr(model, field), getattr(shipped, field), err_msg=f"{label}: {field}")
        # the feet, and nothing but the feet
        np.testing.assert_array_equal(model.geom_friction[~feet], shipped.geom_friction[~feet], err_msg=label)
        np.testing.assert_array_equal(model.geom_condim[~feet], shipped.geom_condim[~feet], err_msg=label)
        np.testing.assert_array_equal(model.geom_solimp[~feet], shipped.geom_solimp[~feet], err_msg=label)
        scene_feet = bool(changes.get("feet"))
        np.testing.assert_allclose(model.geom_friction[feet], np.tile(mjcf_variants.SCENE_FOOT_FRICTION, (4, 1))
                                   if scene_feet else shipped.geom_friction[feet], rtol=1e-6, err_msg=label)
        assert (model.geom_condim[feet] == (3 if scene_feet else 6)).all(), label
        np.testing.assert_allclose(model.geom_solimp[feet], np.tile(mjcf_variants.DEFAULT_SOLIMP, (4, 1))
                                   if changes.get("foot_solimp") else shipped.geom_solimp[feet], rtol=1e-6, err_msg=label)
        cone = (mujoco.mjtCone.mjCONE_PYRAMIDAL, 1.0) if changes.get("cone") else (shipped.opt.cone, shipped.opt.impratio)
        assert (model.opt.cone, model.opt.impratio) == cone, label
    assert mjcf_variants.changes_of("scene cone+damping 3") == {"cone": True, "damping": 3.0}


def test_a_bad_label_is_refused_by_name():
    for bad in ("damping -1", "damping x", "damping nan", "damping", "dampng 2", "", "soft", "scene feet+"):
        with pytest.raises(ValueError, match="got " + repr(bad).replace("+", r"\+")):
            mjcf_variants.changes_of(bad)
    with pytest.raises(ValueError, match=r"got 'soft' in --mjcfs 'shipped, soft'"):
        mjcf_variants.parse_labels("shipped, soft")
    assert mjcf_variants.parse_labels("shipped, damping 2,shipped") == ["shipped", "damping 2"]


def test_labels_sort_named_first_then_by_damping_then_the_rest():
    labels = ["damping 4", "no damping+scene feet", "scene cone", "damping 0.5", "shipped"]
    assert sorted(labels, key=mjcf_variants.label_order) == ["shipped", "scene cone", "damping 0.5", "damping 4",
                                                             "no damping+scene feet"]
