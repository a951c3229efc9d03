"""PPO extension, plugged into rsl-rl through ``algorithm.class_name``."""

from __future__ import annotations

import torch
from rsl_rl.algorithms import PPO

__all__ = ["AuxiliaryPPO", "minibatch_indices"]


def minibatch_indices(count: int, num_mini_batches: int, device) -> list[torch.Tensor]:
    """A random split of ``range(count)`` into ``num_mini_batches`` equal parts."""
    size = max(count // num_mini_batches, 1)
    perm = torch.randperm(count, device=device)
    return [perm[i : i + size] for i in range(0, count - size + 1, size)]


class AuxiliaryPPO(PPO):
    """rsl-rl PPO that also fits the actor's auxiliary network on every rollout.

    The auxiliary network is DreamWaQ's CENet or the DAAC's disturbance observer. The actor
    supplies it through three methods:

    - ``auxiliary_module()`` -> the ``nn.Module`` to train (or None: plain PPO),
    - ``auxiliary_dataset(storage)`` -> tensors with one row per sample, drawn from the rollout,
    - ``auxiliary_loss(*rows)`` -> a dict of losses with a ``"total"`` entry.

    It is trained by its own Adam optimizer, after each PPO update, for as many epochs and
    mini-batches as PPO uses. The actor's policy reads its output detached, so PPO's gradients never
    reach it. After, not before: the policy's input includes the network's output, and PPO's
    importance ratios and KL (which sets the adaptive learning rate) must compare the policy on the
    inputs it acted on.
    """

    def __init__(self, actor, critic, storage, auxiliary_learning_rate: float = 1e-3, **kwargs):
        super().__init__(actor, critic, storage, **kwargs)
        for name in ("auxiliary_module", "auxiliary_dataset", "auxiliary_loss"):
            if not hasattr(actor, name):
                raise ValueError(f"AuxiliaryPPO needs an actor with {name}() (e.g. DreamWaQActor or DAACActor)")
        module = actor.auxiliary_module()
        self.auxiliary = module
        self.auxiliary_optimizer = (
            torch.optim.Adam(module.parameters(), lr=auxiliary_learning_rate) if module is not None else None
        )

    def update_auxiliary(self) -> dict[str, float]:
        if self.auxiliary is None:
            return {}
        rows = self._raw_actor.auxiliary_dataset(self.storage)
        totals: dict[str, torch.Tensor] = {}
        count = 0
        for _ in range(self.num_learning_epochs):
            for idx in minibatch_indices(rows[0].shape[0], self.num_mini_batches, rows[0].device):
                losses = self._raw_actor.auxiliary_loss(*(r[idx] for r in rows))
                self.auxiliary_optimizer.zero_grad()
                losses["total"].backward()
                if self.is_multi_gpu:
                    self._reduce_auxiliary_gradients()
                torch.nn.utils.clip_grad_norm_(self.auxiliary.parameters(), self.max_grad_norm)
                self.auxiliary_optimizer.step()
                for key, value in losses.items():  # summed on the device: one host read per key at the end
                    totals[key] = totals[key] + value.detach() if key in totals else value.detach()
                count += 1
        return {f"auxiliary_{k}": float(v) / max(count, 1) for k, v in totals.items()}

    def _reduce_auxiliary_gradients(self) -> None:
        from rsl_rl.utils import reduce_gradients_in_buckets

        reduce_gradients_in_buckets(self.auxiliary.parameters(), self.gpu_world_size, self.grad_reduce_bucket_mb)

    def update(self) -> dict[str, float]:
        losses = super().update()
        losses.update(self.update_auxiliary())
        return losses

    def save(self) -> dict:
        saved = super().save()
        if self.auxiliary_optimizer is not None:
            saved["auxiliary_optimizer_state_dict"] = self.auxiliary_optimizer.state_dict()
        return saved

    def load(self, loaded_dict: dict, load_cfg: dict | None, strict: bool) -> bool:
        result = super().load(loaded_dict, load_cfg, strict)
        wants_optimizer = load_cfg is None or load_cfg.get("optimizer")
        if wants_optimizer and self.auxiliary_optimizer is not None and "auxiliary_optimizer_state_dict" in loaded_dict:
            self.auxiliary_optimizer.load_state_dict(loaded_dict["auxiliary_optimizer_state_dict"])
        return result
