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


def test_a_module_launched_at_its_own_block_size_also_compiles_at_it(tmp_path):
    """A launch that asks for a block size (MuJoCo-Warp's tile kernels) runs at 1 on the CPU, but a CUDA launch looks
    the module up at the size asked for: the recorder keeps that size, and the module compiles under that name too."""
    from hfplp_newton.tools.warmup import requested_block_dims

    from . import warp_block_kernels as k

    a = wp.zeros(8, dtype=float, device="cpu")
    launch, launch_tiled = wp.launch, wp.launch_tiled
    with requested_block_dims() as requested:
        wp.launch(k.fill_one, dim=8, inputs=[a], device="cpu", block_dim=64)
        wp.launch_tiled(k.fill_one, dim=[2], inputs=[a], device="cpu", block_dim=32)
        wp.launch(k.fill_one, dim=8, inputs=[a], device="cpu")  # the module's own size: nothing to record
    assert (wp.launch, wp.launch_tiled) == (launch, launch_tiled)  # Warp's own again
    assert requested == {k.fill_one.module: {32, 64}}
    assert a.numpy().tolist() == [1.0] * 8  # the launches ran
    module = k.fill_one.module
    written = compile_modules([module], 90, str(tmp_path), block_dim=64)
    name = module.get_module_identifier(block_dim=64)
    assert written == [str(tmp_path / name)] and name != module.get_module_identifier(block_dim=module.options["block_dim"])
    assert (tmp_path / name / f"{name}.sm90.cubin").read_bytes()[:4] == b"\x7fELF"
    assert module.options["block_dim"] == 256  # restored


def test_the_manifest_of_an_arch_build_says_when_the_carried_cache_covers_a_task(tmp_path):
    """A cache that holds every module an --arch build listed, for the same task, overrides and Warp, needs no
    parallel builds on the GPU; one module gone, another task or another override, and it does."""
    import hfplp_newton.kernels.terrain as terrain
    from hfplp_newton.tools.warmup import cache_covers, write_manifest

    present: list[str] = []
    written = compile_modules([wp.get_module(terrain.__name__)], 90, str(tmp_path), present=present)
    assert present == written and compile_modules([wp.get_module(terrain.__name__)], 90, str(tmp_path), present=present) == []
    assert present == written * 2  # a kept module is still listed as present
    overrides = ["env.disturbance.enabled=false"]
    assert cache_covers(str(tmp_path), "hfplp", overrides, 90) == 0  # no manifest yet
    write_manifest(str(tmp_path), "hfplp", overrides, 90, present)
    assert cache_covers(str(tmp_path), "hfplp", overrides, 90) == 1
    assert cache_covers(str(tmp_path), "hfplp", overrides, 80) == 0  # another architecture's manifest
    assert cache_covers(str(tmp_path), "dreamwaq", overrides, 90) == 0
    assert cache_covers(str(tmp_path), "hfplp", [], 90) == 0
    (tmp_path / "hfplp-warmup-sm90.json").write_text("{not json")
    assert cache_covers(str(tmp_path), "hfplp", overrides, 90) == 0
    write_manifest(str(tmp_path), "hfplp", overrides, 90, present)
    import shutil

    shutil.rmtree(written[0])
    assert cache_covers(str(tmp_path), "hfplp", overrides, 90) == 0
