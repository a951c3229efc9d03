"""Velocity commands: ranges, and legged_gym's command curriculum."""

import pytest
import torch

from hfplp_newton.config import CommandCfg, ConfigError
from hfplp_newton.mdp.commands import VelocityCommand


def _commands(**kw) -> VelocityCommand:
    cfg = CommandCfg(lin_vel_x=[-1.0, 1.0], curriculum=True, max_curriculum=2.0, **kw)
    return VelocityCommand(cfg, 8, "cpu", torch.Generator().manual_seed(0))


def test_curriculum_widens_on_good_tracking_up_to_the_cap():
    cmd = _commands()
    mask = torch.tensor([True] * 4 + [False] * 4)
    best = 0.02  # weight 1.0 x dt 0.02
    good = torch.full((8,), 0.9 * best)
    cmd.update_curriculum(mask, good, best)
    assert cmd.lin_vel_x_range == (-1.5, 1.5)
    for _ in range(3):
        cmd.update_curriculum(mask, good, best)
    assert cmd.lin_vel_x_range == (-2.0, 2.0)  # capped at max_curriculum
    cmd.resample(torch.ones(8, dtype=torch.bool))
    assert float(cmd.command[:, 0].abs().max()) <= 2.0


def test_curriculum_holds_on_poor_tracking_or_no_resets():
    cmd = _commands()
    best = 0.02
    mask = torch.tensor([True] * 4 + [False] * 4)
    # the tracking of envs that did not reset does not count
    sums = torch.cat([torch.full((4,), 0.5 * best), torch.full((4,), best)])
    cmd.update_curriculum(mask, sums, best)
    cmd.update_curriculum(torch.zeros(8, dtype=torch.bool), torch.full((8,), best), best)
    assert cmd.lin_vel_x_range == (-1.0, 1.0)


def test_curriculum_off_never_widens_and_a_small_cap_is_refused():
    cfg = CommandCfg(lin_vel_x=[-1.0, 1.0])
    cmd = VelocityCommand(cfg, 4, "cpu", torch.Generator().manual_seed(0))
    cmd.update_curriculum(torch.ones(4, dtype=torch.bool), torch.ones(4), 0.02)
    assert cmd.lin_vel_x_range == (-1.0, 1.0)
    with pytest.raises(ConfigError, match="max_curriculum"):
        VelocityCommand(CommandCfg(lin_vel_x=[-1.0, 1.0], curriculum=True, max_curriculum=0.5), 4, "cpu", torch.Generator())


def test_env_refuses_a_curriculum_without_the_tracking_term():
    from tests.conftest import make_env

    with pytest.raises(ConfigError, match="tracking_lin_vel"):
        make_env(1, overrides=["env.commands.curriculum=true", "env.rewards.weights.tracking_lin_vel=0.0"])
