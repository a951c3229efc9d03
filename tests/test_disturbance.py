"""Body-force disturbances: the schedule's statistics, and Newton's response to a known force."""

import pytest
import torch
import warp as wp

from hfplp_newton.config import ConfigError, DisturbanceCfg
from hfplp_newton.disturbance import DisturbanceGenerator

from .conftest import make_env


def test_schedule_statistics():
    cfg = DisturbanceCfg(enabled=True)
    n = 4000
    gen = DisturbanceGenerator(cfg, n, wp.zeros(n, dtype=wp.int32), seed=3, device="cpu")
    gen.reset(torch.ones(n, dtype=torch.bool))
    share = gen.disturbed.float().mean().item()
    assert abs(share - 0.6) < 0.03, share
    forces = []
    for _ in range(300):  # 6 s of policy steps at 50 Hz
        gen.advance(0.02)
        forces.append(gen.force_ext.clone())
    f = torch.stack(forces)  # (steps, envs, 3)
    quiet = gen.disturbed == 0
    assert torch.all(f[:, quiet] == 0.0)
    active = f[:, ~quiet]
    lo, hi = torch.tensor(cfg.force_min), torch.tensor(cfg.force_max)
    assert torch.all(active >= lo) and torch.all(active <= hi)
    nonzero = active[active.abs().sum(-1) > 0]
    assert abs(nonzero[:, 0].mean().item()) < 5.0 and abs(nonzero[:, 2].mean().item() + 100.0) < 8.0
    # a force is held for U(1, 4) s: consecutive changes of one env are at least 1 s apart
    changes = (f[1:, ~quiet] != f[:-1, ~quiet]).any(-1)  # (steps-1, disturbed envs)
    for env in range(0, changes.shape[1], 97):
        steps = torch.nonzero(changes[:, env]).flatten()
        if len(steps) > 1:
            assert (steps[1:] - steps[:-1]).min().item() >= 1.0 / 0.02 - 1


def test_force_curriculum_scales_the_range_and_only_training_starts_it():
    n, ramp = 2000, 50
    cfg = DisturbanceCfg(enabled=True, duration_s=[0.02, 0.02], curriculum_steps=ramp)  # a new force every step
    gen = DisturbanceGenerator(cfg, n, wp.zeros(n, dtype=wp.int32), seed=1, device="cpu")
    assert float(gen.force_scale[0]) == 1.0  # as built (play, evaluation): the full range
    gen.start_curriculum()
    gen.reset(torch.ones(n, dtype=torch.bool))
    lo, hi = torch.tensor(cfg.force_min), torch.tensor(cfg.force_max)
    for k in range(1, 2 * ramp):
        gen.advance(0.02)
        scale = min(k / ramp, 1.0)
        assert abs(float(gen.force_scale[0]) - scale) < 1e-5
        f = gen.force_ext[gen.disturbed == 1]
        assert torch.all(f >= scale * lo - 1e-3) and torch.all(f <= scale * hi + 1e-3)
        if k in (ramp // 5, ramp):  # the range in use is reached, not just bounded
            assert f[:, 2].min() < 0.9 * scale * lo[2] and f[:, 0].max() > 0.9 * scale * hi[0]
    saved = gen.state_dict()
    gen.start_curriculum()
    gen.load_state_dict(saved)
    assert float(gen.force_scale[0]) == 1.0
    with pytest.raises(ValueError, match="force_scale must be one value in"):
        gen.load_state_dict({"force_scale": torch.tensor([1.5])})
    with pytest.raises(ConfigError, match="curriculum_steps must be a non-negative integer, got -1"):
        DisturbanceGenerator(DisturbanceCfg(curriculum_steps=-1), 2, wp.zeros(2, dtype=wp.int32), seed=0, device="cpu")


def test_reset_disables_schedule_when_inactive():
    gen = DisturbanceGenerator(DisturbanceCfg(enabled=False), 100, wp.zeros(100, dtype=wp.int32), seed=0, device="cpu")
    gen.reset(torch.ones(100, dtype=torch.bool))
    assert int(gen.disturbed.sum()) == 0


def test_constant_force_changes_momentum_by_f_dt():
    """In free flight, total momentum changes by (F + M g) T: the base force enters as Newton's body_f."""
    force = [30.0, -20.0, 15.0]
    env = make_env(
        2,
        overrides=[
            "env.robot.init_height=3.0",
            f"env.disturbance.pull={force}",
            "env.actuator.kp=0.0",
            "env.actuator.kd=0.0",
            "env.domain_rand.kp_factor=[1.0, 1.0]",
            "env.domain_rand.kd_factor=[1.0, 1.0]",
        ],
    )
    sim = env.sim
    # start at rest, high above the ground, so that no contact acts
    sim.write_state(torch.ones(2, dtype=torch.bool), sim.joint_q.clone(), torch.zeros_like(sim.joint_qd))
    mass = sim.body_mass  # (envs, bodies)

    def momentum():
        return (mass.unsqueeze(-1) * sim.body_qd[..., :3]).sum(dim=1)

    p0 = momentum()
    steps = 10
    for _ in range(steps):
        env.step(torch.zeros(env.num_envs, env.num_actions))
    duration = steps * env.dt
    gravity = torch.tensor([0.0, 0.0, -9.81]) * mass.sum(dim=1, keepdim=True)
    impulse = momentum() - p0 - gravity * duration
    torch.testing.assert_close(impulse, torch.tensor(force).expand(2, 3) * duration, rtol=2e-3, atol=2e-2)
    torch.testing.assert_close(env.external_force_world, torch.tensor(force).expand(2, 3))
    # the critic sees F_ext in the base frame, scaled, as its last three entries
    scale = env.cfg.observations.scales["external_force"]
    torch.testing.assert_close(env.obs["critic"][:, -3:], env.external_force_base * scale)
    torch.testing.assert_close(env.obs["labels"][:, -3:], env.external_force_base)
