"""The graphed PPO update (hfplp_newton.rl.graphed_update): rsl-rl's update step for step, its checks and its config.

On the CPU the graphed update runs its steps eagerly; that path is what is compared here with rsl-rl's own update.
The CUDA recording replays those same steps (tools/experiments/graphed_update_check.py compares it on a GPU).
"""

import copy
from types import SimpleNamespace

import pytest
import torch

from hfplp_newton.config import ConfigError
from hfplp_newton.rl.graphed_update import GraphedPPOUpdate, check_graphable, release_autograd_graph
from hfplp_newton.rl.logging import read_progress
from hfplp_newton.tools.train import parse_args, train

from .conftest import TINY_TRAIN as TINY
from .conftest import load_experiment

FUSED = ["--set", "train.fused_optimizer=true"]
# a small desired KL, so the adaptive schedule moves the learning rate in these few updates
ADAPTIVE = ["--set", "train.algorithm.desired_kl=0.0005", "--max-iterations", "3"]


@pytest.mark.parametrize("task", ["hfplp", "dreamwaq", "hfplp_daac"])
def test_graphed_update_trains_the_same_run_as_rsl_rl_and_resumes(task, tmp_path, request):
    # stage 2's DAAC (AuxiliaryPPO: the DO trained eagerly after the graphed PPO update) on a stand-in base
    base = ["--base", request.getfixturevalue("tiny_hfplp_run")] if task == "hfplp_daac" else []

    def run(name, *extra):
        return train(parse_args(["--task", task, *base, "--logdir", str(tmp_path / name), "--seed", "3", *TINY, *FUSED,
                                 *ADAPTIVE, *extra]))

    (plain, plain_runner), (graphed, graphed_runner) = run("plain"), run("graphed", "--set", "train.graphed_update=true")
    assert isinstance(graphed_runner.alg.graphed_update, GraphedPPOUpdate)
    models = ("actor", "critic", "auxiliary") if task == "hfplp_daac" else ("actor", "critic")
    for model in models:
        want = getattr(plain_runner.alg, model).state_dict()
        for key, value in getattr(graphed_runner.alg, model).state_dict().items():
            # the DO learns eagerly in both runs, on rollouts whose actions differ by the PPO updates' last-bit
            # rounding; Adam turns a near-zero gradient's rounding into up to a whole step (lr 1e-3), so its weights
            # agree to a few steps (2026-12-25: 1.7e-4), where a DO left untrained would be off by its training (0.02 in
            # two iterations)
            atol = 2e-3 if model == "auxiliary" or "observer" in key else 1e-6
            torch.testing.assert_close(value, want[key], rtol=1e-5, atol=atol, msg=f"{model}.{key}")
    rates = [[row["learning_rate"] for row in read_progress(s["run_dir"] + "/progress.csv")] for s in (plain, graphed)]
    assert len(set(rates[0])) > 1, f"the schedule never moved the learning rate: {rates[0]}"
    assert rates[1] == rates[0]  # the adaptive schedule in float64, rsl-rl's arithmetic to the bit
    assert graphed_runner.alg.learning_rate == plain_runner.alg.learning_rate
    lrs = [g["lr"] for g in graphed_runner.alg.optimizer.state_dict()["param_groups"]]
    assert all(type(lr) is float for lr in lrs), f"a checkpoint must keep a float learning rate, got {lrs}"
    resumed, runner = train(parse_args(["--resume", graphed["run_dir"], *TINY, "--max-iterations", "4"]))
    assert resumed["iterations"] == 4 and isinstance(runner.alg.graphed_update, GraphedPPOUpdate)


def test_graphed_update_losses_are_rsl_rls(tmp_path):
    """The update's returned losses (the log's value, surrogate and entropy) match rsl-rl's on the same rollout."""
    seen = {}
    for name, extra in (("plain", []), ("graphed", ["--set", "train.graphed_update=true"])):
        _, runner = train(parse_args(["--task", "hfplp", "--logdir", str(tmp_path / name), "--seed", "4", *TINY, *FUSED,
                                      "--max-iterations", "1"]))
        update = runner.alg.update
        losses = []
        runner.alg.update = lambda update=update, losses=losses: losses.append(update()) or losses[-1]
        runner.learn(num_learning_iterations=1)
        seen[name] = losses[0]
    assert set(seen["graphed"]) == set(seen["plain"])
    for key, value in seen["plain"].items():
        assert seen["graphed"][key] == pytest.approx(value, rel=1e-4, abs=1e-7), key


@pytest.mark.parametrize(
    "extra, message",
    [
        ([], "needs train.fused_optimizer=true"),
        ([*FUSED, "--set", 'train.torch_compile_mode="default"'], "got 'default'"),
    ],
)
def test_graphed_update_config_errors_name_the_setting(extra, message, tmp_path):
    with pytest.raises(ConfigError, match=message):
        train(parse_args(["--task", "hfplp", "--logdir", str(tmp_path), *TINY, "--set", "train.graphed_update=true",
                          *extra]))


def _alg(**changes):
    param = torch.nn.Parameter(torch.zeros(2))
    models = SimpleNamespace(is_recurrent=False)
    alg = SimpleNamespace(actor=models, critic=models, rnd=None, symmetry=None, is_multi_gpu=False,
                          use_mixed_precision=False, optimizer=torch.optim.Adam([param], fused=True))
    for key, value in changes.items():
        setattr(alg, key, value)
    return alg


@pytest.mark.parametrize(
    "changes, message",
    [
        ({"rnd": object()}, "RND"),
        ({"symmetry": object()}, "symmetry"),
        ({"is_multi_gpu": True}, "multi-GPU"),
        ({"use_mixed_precision": True}, "mixed precision"),
        ({"actor": SimpleNamespace(is_recurrent=True)}, "recurrent"),
        ({"optimizer": torch.optim.Adam([torch.nn.Parameter(torch.zeros(2))])}, "Adam\\(fused=None\\)"),
        ({"optimizer": torch.optim.SGD([torch.nn.Parameter(torch.zeros(2))], lr=0.1)}, "got SGD"),
    ],
)
def test_check_graphable_names_what_it_does_not_support(changes, message):
    check_graphable(_alg())  # the plain case passes
    with pytest.raises(ValueError, match=message):
        check_graphable(_alg(**changes))


@pytest.mark.parametrize("task, aux", [("hfplp", []), ("hfplp_daac", []), ("hfplp_daac", ["--auxiliary"])])
def test_the_check_script_restores_one_state_and_finds_both_updates_alike(task, aux, tmp_path, request):
    """tools/experiments/graphed_update_check.py on the CPU: both updates start from the same restored state. For DAAC
    that state includes the DO's weights and its own Adam, and both ways end with the DO's update, as training runs
    them: eager, or with ``--auxiliary`` the graphed one on the graphed way."""
    import json

    base = ["--set", f"daac.base_checkpoint={request.getfixturevalue('tiny_hfplp_run')}"] if task == "hfplp_daac" else []
    main = load_experiment("graphed_update_check").main
    out = tmp_path / "check.json"
    assert main(["--task", task, *base, *aux, "--device", "cpu", "--num-envs", "4", "--steps-per-env", "8", "--reps", "1",
                 "--set", "env.terrain.kind=plane", "--json", str(out)]) == 0  # fmt: skip
    result = json.loads(out.read_text())
    assert result["auxiliary"] == ("graphed" if aux else "eager" if task == "hfplp_daac" else "none")
    assert result["max_param_diff"] <= 1e-5 * result["max_param"] and result["agrees"]
    assert result["learning_rate"]["graphed"] == result["learning_rate"]["eager"]  # the schedule runs in float64
    versus = result["versus_eager"]
    assert versus["eager_repeat"] == {"max": 0.0, "rel": 0.0}  # rsl-rl's update on the CPU is deterministic
    assert versus["eager_ulp"]["max"] > 0.0, "a one-ulp higher learning rate must move some parameter"
    assert result["losses"]["graphed"].keys() == result["losses"]["eager"].keys()  # DAAC: the DO's losses both ways
    for key, value in result["losses"]["eager"].items():
        assert result["losses"]["graphed"][key] == pytest.approx(value, rel=1e-4, abs=1e-7), key
    assert len(result["update_s_all"]["eager"]) == len(result["update_s_all"]["graphed"]) == 1


def test_a_recording_is_renewed_when_what_it_holds_changes_and_rebound_buffers_go_back_in_place(tmp_path):
    """The CUDA-only bookkeeping, on the CPU: the capture key follows the critic warm-up (requires_grad), a checkpoint
    load (Adam's state storages) and the minibatch shape; a normalizer's re-bound ``_std`` is copied back."""
    _, runner = train(parse_args(["--task", "hfplp", "--logdir", str(tmp_path), "--seed", "2", *TINY, *FUSED,
                                  "--set", "train.graphed_update=true", "--set", "train.actor.obs_normalization=true"]))
    graphed = runner.alg.graphed_update
    key = graphed._capture_key()
    assert graphed._capture_key() == key
    actor_param = next(runner.alg.actor.parameters())
    actor_param.requires_grad_(False)
    assert graphed._capture_key() != key
    actor_param.requires_grad_(True)
    assert graphed._capture_key() == key
    saved = copy.deepcopy(runner.alg.optimizer.state_dict())  # as torch.load gives it: tensors of their own
    runner.alg.optimizer.load_state_dict(saved)
    assert graphed._capture_key() != key

    graphed.pin_buffers()
    norm = runner.alg.actor.obs_normalizer
    pinned_std = norm._std
    norm.update(torch.randn(64, norm._mean.shape[-1]) * 3.0)  # rsl-rl re-binds _std here
    assert norm._std is not pinned_std
    fresh = norm._std.clone()
    graphed._restore_pinned()
    assert norm._std is pinned_std
    torch.testing.assert_close(pinned_std, fresh)


@pytest.mark.parametrize("task", ["hfplp", "dreamwaq", "hfplp_daac"])
def test_a_minibatch_step_reads_nothing_back_to_the_host(task, tmp_path, monkeypatch, request):
    """What a CUDA graph recording refuses, caught on the CPU: a minibatch step may not read the device. The host reads
    that broke the first GPU recording (2026-12-23, H100: ``torch.normal``'s check that std >= 0) and the usual ones
    (``.item()``, ``.tolist()``, ``bool()`` of a tensor) raise inside ``GraphedPPOUpdate.step`` here."""
    base = ["--base", request.getfixturevalue("tiny_hfplp_run")] if task == "hfplp_daac" else []
    steps = []
    step = GraphedPPOUpdate.step

    def refuse(what):
        def read(*args, **kwargs):
            raise AssertionError(f"a minibatch step read the device: {what}")
        return read

    def checked_step(self):
        with monkeypatch.context() as m:
            m.setattr(torch, "normal", refuse("torch.normal"))
            for name in ("item", "tolist", "__bool__"):
                m.setattr(torch.Tensor, name, refuse(f"Tensor.{name}"))
            step(self)
        steps.append(1)

    monkeypatch.setattr(GraphedPPOUpdate, "step", checked_step)
    train(parse_args(["--task", task, "--logdir", str(tmp_path / "run"), *TINY, *FUSED, *base,
                      "--set", "train.graphed_update=true"]))
    assert steps, "the run made no graphed minibatch step"


@pytest.mark.parametrize("task", ["hfplp", "dreamwaq"])
def test_the_graph_an_eager_update_leaves_is_released_before_a_recording_without_a_random_draw(task, tmp_path):
    """What broke the second GPU recording (2026-12-23, H100): rsl-rl's eager update leaves the actor's distribution
    holding its last graph, whose gradient accumulators live on the legacy stream. The release keeps the distribution's
    values, holds no graph after it and leaves torch's random stream where it was (the CPU runs stay rsl-rl's)."""
    _, runner = train(parse_args(["--task", task, "--logdir", str(tmp_path), "--seed", "4", *TINY]))
    actor = runner.alg.actor
    obs = runner.env.get_observations()
    actor.distribution.update(actor.mlp(actor.get_latent(obs, None, None)))  # as an update's minibatch leaves it
    held = actor.distribution.mean
    assert held.grad_fn is not None
    rng = torch.get_rng_state()
    release_autograd_graph(actor, obs)
    assert actor.distribution.mean.grad_fn is None and actor.distribution.std.grad_fn is None
    torch.testing.assert_close(actor.distribution.mean, held.detach())
    assert torch.equal(torch.get_rng_state(), rng)


def test_the_check_gate_holds_the_graphed_update_to_the_one_ulp_floor():
    """graphed_update_check.agrees: within 4x what a one-ulp learning rate moves (or 1e-3 of the update) passes."""
    check = load_experiment("graphed_update_check")
    start = [torch.zeros(4)]
    want = [torch.tensor([1.0, 0.0, 0.0, 0.0])]
    assert check.update_difference(start, want, [torch.tensor([1.0, 0.0, 0.0, 0.5])]) == {"max": 0.5, "rel": 0.5}
    assert check.update_difference(start, start, start) == {"max": 0.0, "rel": 0.0}
    floor = {"max": 1e-3, "rel": 1e-2}
    assert check.agrees({"max": 1e-2, "rel": 3e-2}, floor, max_param=1.0)
    assert not check.agrees({"max": 1e-2, "rel": 5e-2}, floor, max_param=1.0)
    assert check.agrees({"max": 5e-5, "rel": 5e-2}, floor, max_param=1.0)  # tiny in absolute terms
    assert check.agrees({"max": 1e-2, "rel": 9e-4}, {"max": 0.0, "rel": 0.0}, max_param=1.0)
