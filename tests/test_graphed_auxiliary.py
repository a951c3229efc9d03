"""The graphed auxiliary update (hfplp_newton.rl.graphed_auxiliary): AuxiliaryPPO's eager update of the DO or
CENet step for step, its checks and its config.

On the CPU the graphed update runs its steps eagerly; that path is compared here with the eager update. The CUDA
recording replays those same steps (tools/experiments/graphed_update_check.py --auxiliary compares it on a GPU).
"""

import copy

import pytest
import torch

from hfplp_newton.config import ConfigError
from hfplp_newton.rl.graphed_auxiliary import GraphedAuxiliaryUpdate
from hfplp_newton.tools.train import parse_args, train

from .conftest import TINY_TRAIN as TINY
from .conftest import HostTraffic

FUSED = ["--set", "train.fused_optimizer=true"]
GRAPHED_AUX = ["--set", "train.graphed_auxiliary_update=true"]


def _base(task, request):
    return ["--base", request.getfixturevalue("tiny_hfplp_run")] if task == "hfplp_daac" else []


@pytest.mark.parametrize("task, also", [("hfplp_daac", []), ("dreamwaq", []),
                                        ("hfplp_daac", ["--set", "train.graphed_update=true"])])
def test_graphed_auxiliary_update_trains_the_same_run_as_the_eager_one(task, also, tmp_path, request):
    """Two runs from one seed, the auxiliary update eager and graphed (alone, or after the graphed PPO update): every
    weight and every logged auxiliary loss the same to the bit (on the CPU both make the same ops on the same rows)."""
    seen = {}
    for name, extra in (("eager", []), ("graphed", GRAPHED_AUX)):
        _, runner = train(parse_args(["--task", task, *_base(task, request), "--logdir", str(tmp_path / name),
                                      "--seed", "5", *TINY, *FUSED, *also, *extra, "--max-iterations", "2"]))
        update, losses = runner.alg.update, []
        runner.alg.update = lambda update=update, losses=losses: losses.append(update()) or losses[-1]
        runner.learn(num_learning_iterations=1)
        seen[name] = (runner, losses[0])
    (eager, eager_losses), (graphed, graphed_losses) = seen["eager"], seen["graphed"]
    assert isinstance(graphed.alg.graphed_auxiliary_update, GraphedAuxiliaryUpdate)
    assert not hasattr(eager.alg, "graphed_auxiliary_update")
    aux_keys = {k for k in eager_losses if k.startswith("auxiliary_")}
    assert aux_keys and aux_keys <= set(graphed_losses)
    for key in aux_keys:
        assert graphed_losses[key] == eager_losses[key], key
    for model in ("actor", "critic", "auxiliary"):
        want = getattr(eager.alg, model).state_dict()
        for key, value in getattr(graphed.alg, model).state_dict().items():
            assert torch.equal(value, want[key]), f"{model}.{key}"


@pytest.mark.parametrize(
    "task, extra, message",
    [
        ("hfplp_daac", [], "needs train.fused_optimizer=true"),
        ("hfplp", FUSED, "this task's actor has none"),
    ],
)
def test_graphed_auxiliary_update_config_errors_name_the_setting(task, extra, message, tmp_path, request):
    with pytest.raises(ConfigError, match=message):
        train(parse_args(["--task", task, *_base(task, request), "--logdir", str(tmp_path), *TINY, *GRAPHED_AUX,
                          *extra]))


def test_a_recording_is_renewed_when_the_minibatch_or_the_optimizer_changes(tmp_path, request):
    """The CUDA-only bookkeeping, on the CPU: the capture key holds while a minibatch of the same size is gathered
    into the static rows (in place), and changes with the row count (DreamWaQ's dataset) and an optimizer load."""
    _, runner = train(parse_args(["--task", "hfplp_daac", *_base("hfplp_daac", request), "--logdir", str(tmp_path),
                                  *TINY, *FUSED, *GRAPHED_AUX]))
    graphed = runner.alg.graphed_auxiliary_update
    rows = [torch.randn(32, 7), torch.randn(32, 3)]
    graphed._load(rows, torch.arange(8))
    static, key = list(graphed.rows), graphed._capture_key()
    idx = torch.tensor([31, 0, 5, 9, 2, 2, 17, 30])
    graphed._load(rows, idx)
    assert all(a is b for a, b in zip(graphed.rows, static)) and graphed._capture_key() == key
    for got, src in zip(graphed.rows, rows):
        assert torch.equal(got, src[idx])
    graphed._load(rows, torch.arange(6))
    assert graphed._capture_key() != key
    graphed._load(rows, torch.arange(8))
    key = graphed._capture_key()
    saved = copy.deepcopy(runner.alg.auxiliary_optimizer.state_dict())  # as torch.load gives it: tensors of its own
    runner.alg.auxiliary_optimizer.load_state_dict(saved)
    assert graphed._capture_key() != key


def test_an_auxiliary_minibatch_step_moves_nothing_between_host_and_device(tmp_path, monkeypatch, request):
    """What a CUDA graph recording refuses, caught on the CPU (``HostTraffic``: reads, uploads, boolean masks): none in
    any step, the first (which makes the loss sums) included."""
    traffic = []
    step = GraphedAuxiliaryUpdate.step

    def checked_step(self):
        with HostTraffic() as seen:
            step(self)
        traffic.append(seen.ops)

    monkeypatch.setattr(GraphedAuxiliaryUpdate, "step", checked_step)
    train(parse_args(["--task", "hfplp_daac", *_base("hfplp_daac", request), "--logdir", str(tmp_path / "run"),
                      *TINY, *FUSED, *GRAPHED_AUX]))
    assert len(traffic) > 1 and not any(traffic), traffic


def test_a_run_with_the_graphed_auxiliary_update_resumes_with_it(tmp_path, request):
    """A resumed run reads the setting from its saved config and graphs the auxiliary update again; the resumed
    checkpoint's auxiliary Adam state is loaded into the optimizer the graph steps (a load makes its state anew)."""
    first, _ = train(parse_args(["--task", "hfplp_daac", *_base("hfplp_daac", request), "--logdir", str(tmp_path),
                                 *TINY, *FUSED, *GRAPHED_AUX]))
    resumed, runner = train(parse_args(["--resume", first["run_dir"], *TINY, "--max-iterations", "3"]))
    assert resumed["iterations"] == 3
    graphed = runner.alg.graphed_auxiliary_update
    assert isinstance(graphed, GraphedAuxiliaryUpdate) and graphed.optimizer() is runner.alg.auxiliary_optimizer
    assert runner.alg.auxiliary_optimizer.state, "the resumed auxiliary Adam has no state"
