"""Compile a task's Warp kernels into the kernel cache, in parallel, before the first training run.

Warp compiles each module on first use, one after another. On heightfield terrain MuJoCo-Warp adds one
collision kernel per geometry type touching the terrain, each taking over a minute to compile for a GPU.
This tool builds a two-world env once per ``env.robot.terrain_collision_shapes`` pattern, each in its
own process, so those kernels compile side by side; later runs load them from the cache
(``~/.cache/warp``).

With ``--arch`` it needs no GPU: the env is built and stepped on the CPU, and every Warp module it
loaded is compiled ahead of time for that CUDA architecture (CUBIN, as GPU runs load it: see
``hfplp_newton.device.compile_to_cubin``) into
the kernel cache's layout. A module launched with its own ``block_dim`` (MuJoCo-Warp's tile kernels: the CPU runs
them at 1) is compiled at the block size the launch asked for as well, under the name a CUDA launch of it looks up. A
kernel whose block size or code is chosen only on a GPU (``device.is_cuda`` branches) gets another name there and
still compiles there on first use. The build leaves a manifest of its modules in the cache (``hfplp-warmup-sm90.json``):
on the GPU machine the cache is carried to, a warm-up that finds every one of them there skips the parallel builds and
checks the cache with one build, which compiles only what a GPU alone picks (2026-12-25 on an H100: two modules).

Examples:
    hfplp-warmup --task hfplp --device cuda
    hfplp-warmup --task hfplp --arch 90 --cache-dir /tmp/warp_sm90      # on a CPU machine, for H100/H200
"""

from __future__ import annotations

import argparse
import contextlib
import json
import subprocess
import sys
import time

__all__ = ["cache_covers", "compile_for_arch", "compile_modules", "main", "requested_block_dims", "warm", "write_manifest"]


def warm(task: str, device: str, overrides: list[str], steps: int = 2) -> float:
    """Build a two-world env of ``task`` and step it; returns the seconds it took."""
    from hfplp_newton.config import load_task
    from hfplp_newton.env import LocomotionEnv

    t0 = time.monotonic()
    cfg = load_task(task, overrides)
    cfg.env.num_envs = 2
    env = LocomotionEnv(cfg.env, device)
    for _ in range(steps):
        env.step(env.actions)
    return time.monotonic() - t0


def compile_for_arch(task: str, overrides: list[str], arch: int, cache_dir: str | None = None) -> list[str]:
    """Build and step ``task`` on the CPU, then compile every module it loaded for CUDA ``arch`` as CUBIN.

    Each module lands in ``cache_dir`` (default: Warp's kernel cache) as ``<id>/<id>.sm<arch>.cubin``
    with its source and meta files, where a CUDA run of the same Warp looks it up. Returns the module
    folders written (those already there are kept as they are).
    """
    import warp as wp
    from warp._src import context  # Warp lists its modules only here

    with requested_block_dims() as requested:
        warm(task, "cpu", overrides)
    loaded = [m for m in context.user_modules.values() if m.execs]
    root = cache_dir if cache_dir is not None else wp.config.kernel_cache_dir
    present: list[str] = []
    written = compile_modules(loaded, arch, root, present=present)
    for module, block_dims in requested.items():
        for block_dim in sorted(block_dims):
            written += compile_modules([module], arch, root, block_dim, present=present)
    write_manifest(root, task, overrides, arch, present)
    return written


def _manifest_path(root: str, arch: int) -> str:
    import os

    return os.path.join(root, f"hfplp-warmup-sm{arch}.json")


def write_manifest(root: str, task: str, overrides: list[str], arch: int, folders: list[str]) -> None:
    """Record in ``root`` which module folders a build of ``task`` (with ``overrides``) needs for CUDA ``arch``, for
    :func:`cache_covers` to check on the GPU machine the cache is carried to."""
    import os

    import warp as wp

    from hfplp_newton.io import atomic_write_json

    atomic_write_json(_manifest_path(root, arch), {
        "task": task, "overrides": list(overrides), "arch": arch, "warp": wp.config.version,
        "modules": sorted({os.path.basename(f) for f in folders}),
    })


def cache_covers(root: str, task: str, overrides: list[str], arch: int) -> int:
    """The number of modules of ``task`` (with ``overrides``) that ``root`` holds for CUDA ``arch`` when a
    ``--arch`` build of the same task, overrides and Warp version put every one of them there; 0 otherwise."""
    import json
    import os

    import warp as wp

    try:
        with open(_manifest_path(root, arch)) as f:
            manifest = json.load(f)
    except (OSError, ValueError):
        return 0
    same = (manifest.get("task"), manifest.get("overrides"), manifest.get("warp")) == (task, list(overrides), wp.config.version)
    modules = manifest.get("modules") or []
    if not same or not all(os.path.isdir(os.path.join(root, m)) for m in modules):
        return 0
    return len(modules)


@contextlib.contextmanager
def requested_block_dims():
    """Record, while inside, the ``block_dim`` each Warp launch asks for (``wp.launch`` and ``wp.launch_tiled``) where it
    is not its module's default: yields ``{module: {block_dim, ...}}``. On the CPU Warp runs such a launch at 1, but a
    CUDA launch compiles and looks up the module at the size asked for."""
    import warp as wp
    from warp._src import context

    requested: dict = {}
    originals = {name: getattr(context, name) for name in ("launch", "launch_tiled")}
    inside = []  # a launch_tiled under way: the launch it makes asks for the CPU's size, not the caller's

    def recording(name):
        def launch(kernel, *args, **kwargs):
            block_dim = kwargs.get("block_dim")
            if not inside and block_dim is not None and block_dim != kernel.module.options["block_dim"]:
                requested.setdefault(kernel.module, set()).add(int(block_dim))
            inside.append(name)
            try:
                return originals[name](kernel, *args, **kwargs)
            finally:
                inside.pop()
        return launch

    try:
        for name in originals:
            setattr(context, name, recording(name))
            setattr(wp, name, getattr(context, name))
        yield requested
    finally:
        for name, function in originals.items():
            setattr(context, name, function)
            setattr(wp, name, function)


def compile_modules(modules: list, arch: int, root: str, block_dim: int | None = None,
                    present: list[str] | None = None) -> list[str]:
    """Compile Warp ``modules`` for CUDA ``arch`` as CUBIN into the cache layout under ``root``, at each module's
    default block size or at ``block_dim``; returns the module folders written (one already there is kept). Every
    module's folder, written or kept, is appended to ``present`` when given."""
    import os
    import shutil
    import tempfile

    import warp as wp

    os.makedirs(root, exist_ok=True)
    written = []
    for module in modules:
        default = module.options["block_dim"]
        try:
            with tempfile.TemporaryDirectory(dir=root) as tmp:
                module.options["block_dim"] = default if block_dim is None else block_dim  # the size it compiles at
                (artifact,) = wp.compile_aot_module(module, arch=arch, module_dir=tmp, use_ptx=False)
                name = os.path.basename(str(artifact)).split(f".sm{arch}")[0]
                folder = os.path.join(root, name)
                if not os.path.isdir(folder):
                    shutil.copytree(tmp, folder)
                    written.append(folder)
                if present is not None:
                    present.append(folder)
        except Exception as err:  # noqa: BLE001  one module that fails here still compiles on the GPU at first use
            lines = str(err).strip().splitlines()
            print(f"[hfplp-warmup] note: {module.name} not compiled here: {lines[-1] if lines else type(err).__name__}",
                  flush=True)
        finally:
            module.options["block_dim"] = default
    return written


def _child(args: argparse.Namespace, pattern: str | None) -> list[str]:
    cmd = [sys.executable, "-m", "hfplp_newton.tools.warmup", "--task", args.task, "--device", args.device, "--single"]
    for text in args.overrides:
        cmd += ["--set", text]
    if pattern is not None:
        cmd += ["--set", f"env.robot.terrain_collision_shapes={json.dumps([pattern])}"]
    return cmd


def main(argv: list[str] | None = None) -> int:
    from hfplp_newton.config import ConfigError, load_task

    p = argparse.ArgumentParser(prog="hfplp-warmup", description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--task", default="hfplp", help="task name or TOML path")
    p.add_argument("--device", default="auto", help="auto | cpu | cuda | cuda:N")
    p.add_argument("--set", dest="overrides", action="append", default=[], metavar="KEY=VALUE")
    p.add_argument("--arch", type=int, default=None,
                   help="compile on the CPU for this CUDA architecture (90: H100, H200) instead of building on --device")
    p.add_argument("--cache-dir", default=None, help="with --arch: where to write (default: Warp's kernel cache)")
    p.add_argument("--single", action="store_true", help=argparse.SUPPRESS)  # one env build, in this process
    args = p.parse_args(argv)
    if args.arch is not None and not 50 <= args.arch <= 200:
        print(f"hfplp-warmup: error: --arch must be a CUDA compute capability such as 90, got {args.arch}", file=sys.stderr)
        return 2
    if args.cache_dir is not None and args.arch is None:
        print("hfplp-warmup: error: --cache-dir is for --arch (a run on --device writes Warp's own cache)", file=sys.stderr)
        return 2
    try:
        cfg = load_task(args.task, args.overrides)
        if args.arch is not None:
            t0 = time.monotonic()
            written = compile_for_arch(args.task, args.overrides, args.arch, args.cache_dir)
            print(f"[hfplp-warmup] {len(written)} modules compiled for sm_{args.arch} in {time.monotonic() - t0:.0f} s")
            return 0
        if args.single:
            from hfplp_newton.device import resolve_device

            print(f"[hfplp-warmup] built and stepped in {warm(args.task, resolve_device(args.device), args.overrides):.1f} s")
            return 0
    except (ConfigError, FileNotFoundError, ValueError) as err:
        print(f"hfplp-warmup: error: {err}", file=sys.stderr)
        return 2
    # one process per terrain-touching pattern (its collision kernels), plus the task as configured; a cache an
    # --arch build filled for this device's architecture needs the last build only (it compiles what only a GPU picks)
    patterns = list(cfg.env.robot.terrain_collision_shapes) if cfg.env.terrain.kind == "heightfield" else []
    t0 = time.monotonic()
    covered = _covered_on(args.device, args.task, args.overrides)
    if covered:
        print(f"[hfplp-warmup] the cache holds the {covered} modules an --arch build of {args.task} put there: "
              "one build checks it", flush=True)
        patterns = []
    jobs = [(pat, subprocess.Popen(_child(args, pat))) for pat in patterns]
    failed = [pat for pat, job in jobs if job.wait() != 0]
    if failed:
        print(f"hfplp-warmup: error: the env failed to build with terrain_collision_shapes {failed}", file=sys.stderr)
        return 1
    if subprocess.call(_child(args, None)) != 0:
        return 1
    print(f"[hfplp-warmup] {args.task} kernels cached in {time.monotonic() - t0:.0f} s ({len(patterns)} parallel builds)")
    return 0


def _covered_on(device: str, task: str, overrides: list[str]) -> int:
    """:func:`cache_covers` for Warp's kernel cache and the architecture of ``device`` (0 on a CPU)."""
    import warp as wp

    from hfplp_newton.device import resolve_device

    dev = wp.get_device(resolve_device(device))
    return cache_covers(wp.config.kernel_cache_dir, task, overrides, dev.arch) if dev.is_cuda else 0


if __name__ == "__main__":
    sys.exit(main())
