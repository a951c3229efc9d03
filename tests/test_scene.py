"""The USD scene is the MJCF robot: make_scene round trip, and clear errors on bad scene inputs."""

import os

import numpy as np
import pytest
import warp as wp

from hfplp_newton.config import ConfigError
from hfplp_newton.scene import resolve_scene_path
from hfplp_newton.tools.make_scene import main as make_scene_main
from hfplp_newton.tools.make_scene import mjcf_to_usd

MJCF = os.path.join(os.path.dirname(resolve_scene_path("go2.usda")), "go2_mjcf", "go2.xml")


def _builder(loader: str, path: str):
    import newton

    b = newton.ModelBuilder()
    getattr(b, loader)(path, **({"parse_visuals": False} if loader == "add_mjcf" else {}))
    return b


def test_usd_scene_matches_mjcf(tmp_path):
    import newton

    out = tmp_path / "go2.usda"
    counts = mjcf_to_usd(MJCF, str(out))
    assert counts == {"bodies": 13, "joints": 12, "shapes": 23}
    a, b = _builder("add_mjcf", MJCF), _builder("add_usd", str(out))
    np.testing.assert_allclose(a.body_mass, b.body_mass, rtol=1e-6)
    np.testing.assert_allclose(np.array(a.body_inertia), np.array(b.body_inertia), atol=1e-6)
    np.testing.assert_allclose(np.array(a.body_com), np.array(b.body_com), atol=1e-6)
    np.testing.assert_allclose(a.joint_limit_lower, b.joint_limit_lower, atol=1e-6)
    np.testing.assert_allclose(a.joint_limit_upper, b.joint_limit_upper, atol=1e-6)
    np.testing.assert_allclose(a.joint_damping, b.joint_damping, atol=1e-6)
    np.testing.assert_allclose(a.joint_armature, b.joint_armature, atol=1e-6)
    site = int(newton.ShapeFlags.SITE)
    mu_a = [m for m, f in zip(a.shape_material_mu, a.shape_flags, strict=True) if not int(f) & site]
    np.testing.assert_allclose(sorted(mu_a), sorted(b.shape_material_mu), atol=1e-6)
    # same kinematics at a random configuration
    ma, mb = a.finalize("cpu"), b.finalize("cpu")
    q = ma.joint_q.numpy()
    q[7:] = np.random.default_rng(1).uniform(-0.6, 0.6, 12)
    sa, sb = ma.state(), mb.state()
    newton.eval_fk(ma, wp.array(q), ma.joint_qd, sa)
    newton.eval_fk(mb, wp.array(q), mb.joint_qd, sb)
    np.testing.assert_allclose(sa.body_q.numpy(), sb.body_q.numpy(), atol=1e-5)


def test_committed_scene_is_current(tmp_path):
    out = tmp_path / "go2.usda"
    mjcf_to_usd(MJCF, str(out))
    with open(resolve_scene_path("go2.usda")) as f:
        assert f.read() == out.read_text(), "scenes/go2.usda is stale: rerun tools/make_scene.py"


def test_bad_inputs_fail_clearly(tmp_path, capsys):
    assert make_scene_main([str(tmp_path / "missing.xml"), str(tmp_path / "x.usda")]) == 2
    assert "MJCF file not found" in capsys.readouterr().err
    with pytest.raises(ConfigError, match="USD scene 'nope.usda' not found"):
        resolve_scene_path("nope.usda")


def test_committed_pendulum_is_current(tmp_path):
    from hfplp_newton.tools.make_scene import pendulum_usd

    out = tmp_path / "p.usda"
    pendulum_usd(str(out))
    with open(resolve_scene_path("impact_pendulum.usda")) as f:
        assert f.read() == out.read_text(), "scenes/impact_pendulum.usda is stale: rerun tools/make_scene.py --pendulum"


def test_props_join_every_world_and_follow_resets():
    import torch

    from .conftest import make_env

    env = make_env(2, overrides=['env.props.scenes=["impact_pendulum.usda"]'])
    sim = env.sim
    assert sim.layout.articulation_stride == 2 and sim.model.articulation_count == 4
    q = sim.joint_q.clone()
    q[:, -1] = 1.0  # swing the bob out by 1 rad
    sim.write_state(torch.ones(2, dtype=torch.bool), q, torch.zeros_like(sim.joint_qd))
    rel = sim.body_q[:, -1, :3] - torch.cat([torch.as_tensor(sim.spawn_origins, dtype=torch.float32), torch.zeros(2, 1)], 1)
    torch.testing.assert_close(rel[0], torch.tensor([3.0, np.sin(1.0), 1.3 - np.cos(1.0)], dtype=torch.float32), atol=1e-5, rtol=0)
    env.reset_envs(torch.tensor([0]))
    assert float(sim.joint_q[0, -1]) == 0.0 and float(sim.joint_q[1, -1]) == 1.0
