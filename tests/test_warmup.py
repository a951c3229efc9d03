"""hfplp-warmup --arch: Warp modules compiled on the CPU for a GPU, where a CUDA run looks them up."""

import os

import pytest
import warp as wp

from hfplp_newton.tools.warmup import compile_modules
from hfplp_newton.tools.warmup import main as warmup_main

from .conftest import assert_one_error_line


def test_a_module_compiles_for_sm90_into_the_cache_layout_once(tmp_path):
    import hfplp_newton.kernels.terrain as terrain

    module = wp.get_module(terrain.__name__)
    written = compile_modules([module], 90, str(tmp_path))
    name = module.get_module_identifier(block_dim=module.options["block_dim"])  # the name a CUDA launch uses
    assert written == [str(tmp_path / name)]
    cubin = (tmp_path / name / f"{name}.sm90.cubin").read_bytes()  # machine code, as GPU runs load it
    assert cubin[:4] == b"\x7fELF" and b"sm_90" in cubin
    assert sorted(os.listdir(tmp_path)) == [name]  # no temporary folder left behind
    assert compile_modules([module], 90, str(tmp_path)) == []  # kept, not rewritten


@pytest.mark.parametrize("argv, message", [
    (["--arch", "9"], "got 9"),
    (["--cache-dir", "/tmp/x"], "--cache-dir is for --arch"),
])
def test_bad_arguments_are_one_clear_error(argv, message, capsys):
    assert warmup_main(["--task", "hfplp", *argv]) == 2
    assert_one_error_line(capsys, "hfplp-warmup", message)
