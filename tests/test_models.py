"""DreamWaQ's actor (hfplp_newton/rl/models.py): what its policy reads as the base velocity."""

import pytest
import torch
from tensordict import TensorDict

from hfplp_newton.rl.models import DreamWaQActor

FRAME, HISTORY = 6, 3


def _actor(velocity_input: str) -> DreamWaQActor:
    torch.manual_seed(0)
    obs = _obs(torch.zeros(4, 3))
    return DreamWaQActor(obs, {"actor": ["policy"]}, "actor", 2, history_length=HISTORY, latent_dim=4,
                         encoder_dims=(16,), decoder_dims=(16,), velocity_input=velocity_input, hidden_dims=(16,),
                         distribution_cfg={"class_name": "GaussianDistribution", "init_std": 1.0})


def _obs(velocity: torch.Tensor) -> TensorDict:
    g = torch.Generator().manual_seed(1)
    n = velocity.shape[0]
    return TensorDict({"policy": torch.randn(n, FRAME * HISTORY, generator=g), "proprio": torch.randn(n, FRAME, generator=g),
                       "estimator": velocity}, batch_size=[n])


def test_the_estimate_input_reads_cenet_and_ignores_the_true_velocity():
    actor = _actor("estimate")
    slow, fast = _obs(torch.zeros(4, 3)), _obs(torch.full((4, 3), 2.0))
    torch.testing.assert_close(actor.get_latent(slow), actor.get_latent(fast))
    code = actor.get_latent(slow)[:, FRAME:]
    torch.testing.assert_close(code, actor.estimator(slow["policy"]))


def test_the_oracle_input_reads_the_velocity_observation_and_keeps_cenets_latent():
    actor = _actor("oracle")
    velocity = torch.tensor([[0.5, 0.0, 0.0], [1.0, 0.1, 0.0], [1.5, -0.1, 0.0], [0.0, 0.0, 0.2]])
    obs = _obs(velocity)
    code = actor.get_latent(obs)[:, FRAME:]
    torch.testing.assert_close(code[:, :3], velocity)
    torch.testing.assert_close(code[:, 3:], actor.estimator(obs["policy"])[:, 3:])


def test_an_oracle_policy_cannot_be_exported_and_a_bad_input_is_named():
    with pytest.raises(ValueError, match="cannot be exported"):
        _actor("oracle").as_jit()
    _actor("estimate").as_jit()  # the deployable one exports
    with pytest.raises(ValueError, match="'true'"):
        _actor("true")


def test_the_teacher_input_learns_on_the_true_velocity_and_acts_on_the_estimate_in_eval_mode():
    actor = _actor("teacher")
    velocity = torch.full((4, 3), 1.5)
    obs = _obs(velocity)
    actor.train()
    torch.testing.assert_close(actor.get_latent(obs)[:, FRAME : FRAME + 3], velocity)
    actor.eval()
    torch.testing.assert_close(actor.get_latent(obs)[:, FRAME:], actor.estimator(obs["policy"]))
    exported = actor.as_jit()  # deployed on the estimate: it exports, and acts as in eval mode
    torch.testing.assert_close(exported(obs["policy"]), actor(obs))


def test_the_odometry_input_reads_the_odometry_observation_and_its_export_takes_it_after_the_history():
    actor = _actor("odometry")
    obs = _obs(torch.full((4, 3), 1.5))  # the true velocity, which this input must not read
    odometry = torch.tensor([[0.5, 0.0, 0.0], [1.0, 0.1, 0.0], [1.2, -0.1, 0.0], [0.0, 0.0, 0.2]])
    obs["odometry"] = odometry
    actor.eval()
    code = actor.get_latent(obs)[:, FRAME:]
    torch.testing.assert_close(code[:, :3], odometry)
    torch.testing.assert_close(code[:, 3:], actor.estimator(obs["policy"])[:, 3:])
    exported = actor.as_jit()
    assert exported.input_size == FRAME * HISTORY + 3
    torch.testing.assert_close(exported(torch.cat([obs["policy"], odometry], dim=-1)), actor(obs))
