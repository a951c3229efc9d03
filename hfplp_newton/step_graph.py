"""One CUDA graph for a whole env step: torch terms, masked resets and the Warp substeps.

With the substeps alone captured (``env.sim.capture_graph``), the env's own work is some 500 small
torch launches per policy step, host-bound at 5-7 ms whatever the number of envs
(docs/benchmarks.md). Capturing the step as one graph replays them at GPU speed.

A CUDA graph reads and writes fixed addresses, while the step rebinds attributes to fresh tensors
(``self.terminated = ...``). :class:`StatePins` therefore pins every tensor attribute of the env
and its managers to the buffer it held when the graph was recorded: the graph ends by copying the
new values into those buffers, and anything rebound outside the graph (rsl-rl assigns
``episode_length_buf``) is copied back into them before each replay.
"""

from __future__ import annotations

import torch
import warp as wp

__all__ = ["EnvStepGraph", "StatePins"]


def _same_view(a: torch.Tensor, b: torch.Tensor) -> bool:
    return a.data_ptr() == b.data_ptr() and a.shape == b.shape and a.stride() == b.stride() and a.dtype == b.dtype


class StatePins:
    """Keeps the tensor attributes (and dicts of tensors) of ``owners`` at the buffers they hold now."""

    def __init__(self, owners: list[object]):
        self._pins: list[tuple[object, str, object]] = []
        for owner in owners:
            for name, value in vars(owner).items():
                if isinstance(value, torch.Tensor) or (
                    isinstance(value, dict) and value and all(isinstance(v, torch.Tensor) for v in value.values())
                ):
                    self._pins.append((owner, name, value))

    def restore(self) -> None:
        """Copy rebound values into the pinned buffers and bind the attributes to them again."""
        for owner, name, pinned in self._pins:
            current = getattr(owner, name)
            if current is pinned:
                continue
            if isinstance(pinned, dict):
                if not isinstance(current, dict) or current.keys() != pinned.keys():
                    raise RuntimeError(f"{type(owner).__name__}.{name} changed its keys after the env step was captured")
                for key, buf in pinned.items():
                    _copy_into(buf, current[key], f"{type(owner).__name__}.{name}[{key!r}]")
            else:
                _copy_into(pinned, current, f"{type(owner).__name__}.{name}")
            setattr(owner, name, pinned)


def _copy_into(buf: torch.Tensor, value, where: str) -> None:
    if not isinstance(value, torch.Tensor) or value.shape != buf.shape or value.dtype != buf.dtype:
        got = f"{tuple(value.shape)} {value.dtype}" if isinstance(value, torch.Tensor) else type(value).__name__
        raise RuntimeError(f"{where} became {got} after the env step was captured (was {tuple(buf.shape)} {buf.dtype})")
    if not _same_view(buf, value):
        buf.copy_(value)


class EnvStepGraph:
    """Records ``step_body(actions)`` once as a CUDA graph and replays it.

    Args:
        device: The CUDA device of the env.
        owners: Objects whose tensor attributes carry state from one step to the next.
        generators: torch generators the step draws from (their state advances on every replay).
        step_body: ``(actions) -> outputs``: one policy step, free of host synchronizations and of
            host-side branches on device values.
        actions: A template of the action tensor (shape, dtype, device).
        warmup: Run once on the capture stream before recording, free of side effects on the state:
            libraries such as cuBLAS set up per stream on first use, which a capture cannot record.
    """

    def __init__(self, device: str, owners: list[object], generators: list[torch.Generator], step_body, actions: torch.Tensor,
                 warmup=None):
        if not hasattr(torch.cuda.CUDAGraph, "register_generator_state"):
            raise RuntimeError(f"capturing the env step needs a torch with CUDA-graph-safe generators (>= 2.4), got {torch.__version__}")
        self._actions = actions.clone()
        self.pins = StatePins(owners)
        self.graph = torch.cuda.CUDAGraph()
        for gen in generators:
            self.graph.register_generator_state(gen)
        stream = torch.cuda.Stream(device=self._actions.device)
        stream.wait_stream(torch.cuda.current_stream(self._actions.device))
        if warmup is not None:
            with torch.cuda.stream(stream):
                warmup()
        wp.synchronize_device(device)
        stream.synchronize()
        with wp.ScopedStream(wp.stream_from_torch(stream)), torch.cuda.graph(self.graph, stream=stream):
            wp.capture_begin(force_module_load=False, external=True)
            try:
                self.outputs = step_body(self._actions)
                self.pins.restore()
            finally:
                wp.capture_end()
        torch.cuda.current_stream(self._actions.device).wait_stream(stream)

    def replay(self, actions: torch.Tensor):
        """One policy step; returns the (reused) output tensors of the recorded step."""
        self.pins.restore()
        self._actions.copy_(actions)
        self.graph.replay()
        return self.outputs
