"""Shared fixtures: tiny CPU environments (few worlds, few steps), built once per test session."""

from __future__ import annotations

import importlib.util
import os

import pytest
import torch
import warp as wp
from torch.utils._python_dispatch import TorchDispatchMode

wp.config.quiet = True
os.environ.setdefault("MPLBACKEND", "Agg")


EXPERIMENTS = os.path.join(os.path.dirname(__file__), "..", "tools", "experiments")
"""tools/experiments: a folder of scripts, not a package."""


def load_experiment(name: str):
    """The module of the script ``tools/experiments/<name>.py``."""
    spec = importlib.util.spec_from_file_location(name, os.path.join(EXPERIMENTS, f"{name}.py"))
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def small_env_cfg(num_envs: int = 2, task: str = "hfplp", overrides: list[str] | None = None):
    from hfplp_newton.config import load_task

    cfg = load_task(task, ["env.terrain.kind=plane", *(overrides or [])])
    cfg.env.num_envs = num_envs
    return cfg


def make_env(num_envs: int = 2, task: str = "hfplp", overrides: list[str] | None = None):
    from hfplp_newton.env import LocomotionEnv

    return LocomotionEnv(small_env_cfg(num_envs, task, overrides).env, "cpu")


@pytest.fixture(scope="session")
def plane_env():
    """A 3-world HFPLP env on a plane; tests must not rely on its state at entry."""
    return make_env(3)


def assert_one_error_line(capsys, prog: str, message: str) -> None:
    """The command's stderr is one line, ``<prog>: error: ...``, containing ``message``."""
    err = capsys.readouterr().err.strip()
    assert err.startswith(f"{prog}: error:") and message in err and len(err.splitlines()) == 1, err


TINY_TRAIN = [
    "--device", "cpu", "--num-envs", "4", "--max-iterations", "2", "--no-tensorboard",
    "--set", "env.terrain.kind=plane", "--set", "train.num_steps_per_env=8", "--set", "train.save_interval=1",
    "--set", "train.algorithm.num_mini_batches=2",
]  # fmt: skip
"""CLI arguments of a two-iteration CPU training run with four envs."""


@pytest.fixture(scope="session")
def tiny_hfplp_run(tmp_path_factory) -> str:
    """Run directory of a two-iteration HFPLP training run (a stand-in stage-1 checkpoint)."""
    from hfplp_newton.tools.train import parse_args, train

    summary, _ = train(parse_args(["--task", "hfplp", "--logdir", str(tmp_path_factory.mktemp("logs")), *TINY_TRAIN]))
    return summary["run_dir"]


@pytest.fixture(scope="session")
def tiny_variants(tmp_path_factory, tiny_hfplp_run) -> dict[str, str]:
    """Two-iteration stand-ins for the paper's policies: {variant name: run directory}."""
    from hfplp_newton.tools.train import parse_args, train

    logs = str(tmp_path_factory.mktemp("variants"))
    one = [*TINY_TRAIN, "--max-iterations", "1"]
    dreamwaq, _ = train(parse_args(["--task", "dreamwaq", "--logdir", logs, *one]))
    daac, _ = train(parse_args(["--task", "hfplp_daac", "--base", tiny_hfplp_run, "--logdir", logs, *one]))
    return {"HFPLP-FT": tiny_hfplp_run, "DreamWaQ-FT": dreamwaq["run_dir"], "HFPLP-DAAC": daac["run_dir"]}


class HostTraffic(TorchDispatchMode):
    """Records the dispatcher ops that move data between host and device, which a CUDA graph cannot record and which
    stall a GPU's queue: reads (``.item()``, ``int(t)``; ``nonzero``, ``masked_select`` and ``unique`` size their result
    on the host), uploads of host data (``lift_fresh``: ``torch.tensor(...)``, a Python list as an index), indexing
    with a boolean mask, and ``normal`` with a tensor std, whose ATen kernel checks it with ``.item()`` below the
    dispatcher, where this mode cannot see the read itself (``CHECK_NORMAL_TENSOR_STD``). ``ops`` names them."""

    _HOST = ("lift_fresh", "_local_scalar_dense", "nonzero", "item", "masked_select", "_unique2")
    _TENSOR_STD = ("normal.Tensor_Tensor", "normal.float_Tensor")

    def __init__(self):
        super().__init__()
        self.ops: list[str] = []

    def __torch_dispatch__(self, func, types, args=(), kwargs=None):
        name = func.__name__.split(".")[0]
        if name in self._HOST:
            self.ops.append(name)
        elif func.__name__ in self._TENSOR_STD:
            self.ops.append(func.__name__)
        indices = args[1] if len(args) > 1 and isinstance(args[1], (list, tuple)) else ()
        if any(isinstance(i, torch.Tensor) and i.dtype == torch.bool for i in indices):
            self.ops.append(f"{name} with a boolean mask")  # boolean-mask indexing sizes its result on the host
        return func(*args, **(kwargs or {}))
