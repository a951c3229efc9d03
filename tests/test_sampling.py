"""The rollout's action draw without a host read (hfplp_newton.rl.sampling) against rsl-rl's own."""

import pytest
import torch
from rsl_rl.modules.distribution import GaussianDistribution

from hfplp_newton.rl.sampling import HostFreeGaussianDistribution, sample_without_host_reads

from .conftest import HostTraffic


def _distributions(std_type):
    plain = GaussianDistribution(5, init_std=0.7, std_type=std_type)
    ours = GaussianDistribution(5, init_std=0.7, std_type=std_type)
    ours.load_state_dict(plain.state_dict())
    assert sample_without_host_reads(torch.nn.Sequential(ours)) == 1
    assert type(ours) is HostFreeGaussianDistribution
    return plain, ours


@pytest.mark.parametrize("std_type", ["scalar", "log"])
def test_the_draw_is_rsl_rls_to_the_bit_without_its_host_read(std_type):
    plain, ours = _distributions(std_type)
    mean = torch.randn(64, 5)
    seen = {}
    for name, dist in (("plain", plain), ("ours", ours)):
        dist.update(mean)
        torch.manual_seed(11)
        with HostTraffic() as traffic:
            seen[name] = dist.sample()
        seen[name + "_reads"] = traffic.ops
    assert torch.equal(seen["ours"], seen["plain"])
    assert seen["plain_reads"] == ["normal.Tensor_Tensor"], "rsl-rl's draw changed: this module may have nothing to do"
    assert seen["ours_reads"] == []


def test_only_rsl_rls_own_gaussian_is_changed_and_its_parameters_stay():
    class Other(GaussianDistribution):
        pass

    plain, other = GaussianDistribution(3), Other(3)
    params = plain.std_param
    assert sample_without_host_reads(torch.nn.ModuleList([plain, other])) == 1
    assert plain.std_param is params and type(other) is Other
    assert sample_without_host_reads(torch.nn.ModuleList([plain])) == 0  # already changed


def test_a_training_run_is_the_same_either_way(tmp_path):
    """``train.host_free_sampling`` on and off: the same seeded CPU run, the same progress.csv and weights."""
    from hfplp_newton.rl.logging import read_progress
    from hfplp_newton.tools.train import parse_args, train

    from .conftest import TINY_TRAIN

    def run(name, on):
        summary, runner = train(parse_args(["--task", "hfplp", "--logdir", str(tmp_path / name), "--seed", "6",
                                            *TINY_TRAIN, "--max-iterations", "2", "--set", f"train.host_free_sampling={on}",
                                            "--set", "env.terminations.episode_length_s=0.1"]))
        kinds = {type(m) for m in runner.alg.actor.modules()}
        assert (HostFreeGaussianDistribution in kinds) == (on == "true")
        return read_progress(f"{summary['run_dir']}/progress.csv"), runner.alg.actor.state_dict()

    (ours, ours_w), (plain, plain_w) = run("ours", "true"), run("plain", "false")
    keys = ("mean_reward", "mean_episode_length", "action_std", "vel_tracking_error")
    assert [[r[k] for k in keys] for r in ours] == [[r[k] for k in keys] for r in plain]
    assert all(r["mean_episode_length"] > 0 for r in ours)  # episodes ended: the logged numbers are real
    for k, v in plain_w.items():
        assert torch.equal(ours_w[k], v), k


@pytest.mark.parametrize("on", ["true", "false"])
def test_the_runners_part_of_a_rollout_step_reads_the_host_only_with_rsl_rls_draw(on, tmp_path):
    """``alg.act``, ``alg.process_env_step`` and the episode log of one rollout step, as rsl-rl's loop runs them: with
    the env step as one CUDA graph (whose body ``tests/test_env.py`` checks) nothing else would read the device."""
    from hfplp_newton.tools.train import parse_args, train

    from .conftest import TINY_TRAIN

    _, runner = train(parse_args(["--task", "hfplp", "--logdir", str(tmp_path), "--seed", "1", *TINY_TRAIN,
                                  "--max-iterations", "1", "--set", "train.check_for_nan=false",
                                  "--set", f"train.host_free_sampling={on}"]))
    env, alg = runner.env, runner.alg
    obs = env.get_observations()
    with torch.inference_mode():
        actions = alg.act(obs)
        obs, rewards, dones, extras = env.step(actions)
        with HostTraffic() as acting:
            actions = alg.act(obs)
        with HostTraffic() as after:
            alg.process_env_step(obs, rewards, dones, extras)
            runner.logger.process_env_step(rewards, dones, extras, None)
    assert after.ops == []
    assert acting.ops == ([] if on == "true" else ["normal.Tensor_Tensor"])
