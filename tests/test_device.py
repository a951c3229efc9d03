"""device.py: the device name a user gives, and how Warp compiles for it."""

import pytest
import warp as wp

from hfplp_newton.config import ConfigError
from hfplp_newton.device import compile_to_cubin, resolve_device


@pytest.mark.parametrize("name", ["gpu", "cuda:x", "cuda0"])
def test_a_malformed_device_name_is_one_error_naming_it(name):
    with pytest.raises(ConfigError, match=repr(name)):
        resolve_device(name)


def test_cpu_resolves_to_cpu():
    assert resolve_device("cpu") == "cpu"


@pytest.mark.parametrize("device, expected", [("cpu", None), ("cuda:0", "cubin"), ("cuda", "cubin")])
def test_cuda_runs_compile_to_cubin_and_cpu_runs_are_left_alone(device, expected, monkeypatch):
    monkeypatch.setattr(wp.config, "cuda_output", None)  # restored after the test
    compile_to_cubin(device)
    assert wp.config.cuda_output == expected
