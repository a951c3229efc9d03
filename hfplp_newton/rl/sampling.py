"""The rollout's action draw without a host read (issue 19).

rsl-rl's ``GaussianDistribution.sample`` is ``torch.normal(mean, std)``, and ``torch.normal`` with a tensor std
checks ``std >= 0`` with ``std.min().ge(0).item()``: on a GPU, a device synchronization in every ``alg.act`` of a
rollout. With the env step as one CUDA graph and the episode log per rollout, it is the rollout's last per-step host
read, so the host cannot queue the next step's policy pass while the GPU still runs the env step. rsl-rl clamps the
std to its ``std_range`` (at least 1e-6), so the check never fails. :class:`HostFreeGaussianDistribution` draws
as ``torch.normal`` does, standard normals of the output's shape times std plus mean (ATen's ``normal_out_impl``),
so a run keeps rsl-rl's random numbers and actions to the bit.
"""

from __future__ import annotations

import torch
from rsl_rl.modules.distribution import GaussianDistribution

__all__ = ["HostFreeGaussianDistribution", "sample_without_host_reads", "standard_normals_like"]


def standard_normals_like(mean: torch.Tensor) -> torch.Tensor:
    """The standard normals that ``torch.normal(mean, std)`` draws for an output shaped like ``mean``: ``randn`` of
    that shape, dtype and device (ATen's ``normal_out_impl``), so a draw made from them keeps rsl-rl's random stream."""
    return torch.randn(mean.shape, dtype=mean.dtype, device=mean.device)


class HostFreeGaussianDistribution(GaussianDistribution):
    """rsl-rl's :class:`~rsl_rl.modules.distribution.GaussianDistribution` whose ``sample`` reads nothing back."""

    def sample(self) -> torch.Tensor:
        mean, std = self.mean, self.std
        with torch.no_grad():
            return standard_normals_like(mean).mul_(std).add_(mean)


def sample_without_host_reads(*models: torch.nn.Module) -> int:
    """Make every rsl-rl ``GaussianDistribution`` inside ``models`` (as built, parameters and all) a
    :class:`HostFreeGaussianDistribution`. Returns how many it changed."""
    changed = 0
    for model in models:
        for module in model.modules():
            if type(module) is GaussianDistribution:
                module.__class__ = HostFreeGaussianDistribution
                changed += 1
    return changed
