"""Pick and validate the compute device shared by Warp and torch."""

from __future__ import annotations

import re

from .config import ConfigError

__all__ = ["compile_to_cubin", "resolve_device"]


def resolve_device(name: str = "auto") -> str:
    """``"auto"`` -> ``"cuda:0"`` when Warp sees a GPU, else ``"cpu"``; ``"cuda"`` -> ``"cuda:0"``.

    Raises:
        ConfigError: For a malformed name or a GPU that Warp cannot use.
    """
    import warp as wp

    wp.config.quiet = True
    wp.init()
    if name == "auto":
        return "cuda:0" if wp.is_cuda_available() else "cpu"
    if name == "cpu":
        return "cpu"
    match = re.fullmatch(r"cuda(?::(\d+))?", name)
    if match is None:
        raise ConfigError(f"device must be 'auto', 'cpu', 'cuda' or 'cuda:N', got {name!r}")
    index = int(match.group(1) or 0)
    count = wp.get_cuda_device_count()
    if index >= count:
        raise ConfigError(f"device {name!r} is not available: Warp sees {count} CUDA device(s)")
    return f"cuda:{index}"


def compile_to_cubin(device: str) -> None:
    """On a CUDA ``device``, make Warp compile kernels to CUBIN (the card's machine code) instead of PTX.

    A driver refuses PTX written by a newer NVRTC than its own: PTX ISA 9.4 from CUDA 13.4 fails on a
    13.0 driver with "Unsupported .version 9.4". It loads a CUBIN from any NVRTC of its major version.
    The kernel cache compiled ahead on a CPU machine (``hfplp-warmup --arch``) holds CUBINs for the same
    reason, and a GPU run finds them only when it looks for CUBINs too. Nothing changes on the CPU.
    """
    import warp as wp

    if device.startswith("cuda"):
        wp.config.cuda_output = "cubin"
