"""PPO extensions, plugged into rsl-rl through ``algorithm.class_name``."""

from __future__ import annotations

import torch
from rsl_rl.algorithms import PPO

__all__ = ["EstimatorPPO", "estimator_dataset", "minibatch_indices"]


def estimator_dataset(storage, history: torch.Tensor, velocity_group: str, next_obs_group: str):
    """(history, velocity, o_{t+1}) of every rollout step that has a next step in the same episode.

    The next observation of step t is the stored observation of step t + 1, so the rollout's last
    step and steps that ended an episode (their next stored observation is a new episode's) are dropped.
    """
    obs = storage.observations
    valid = ~storage.dones[:-1].bool().reshape(storage.dones.shape[0] - 1, -1)
    return history[:-1][valid], obs[velocity_group][:-1][valid], obs[next_obs_group][1:][valid]


def minibatch_indices(count: int, num_mini_batches: int, device) -> list[torch.Tensor]:
    """A random split of ``range(count)`` into ``num_mini_batches`` equal parts."""
    size = max(count // num_mini_batches, 1)
    perm = torch.randperm(count, device=device)
    return [perm[i : i + size] for i in range(0, count - size + 1, size)]


class EstimatorPPO(PPO):
    """rsl-rl PPO that also trains the actor's CENet (DreamWaQ) on every rollout.

    The estimator is trained by its own Adam optimizer before each PPO update, on the same
    rollout: velocity targets come from the ``velocity_group`` observation group and the
    reconstruction target is the next step's ``next_obs_group`` observation.
    """

    def __init__(
        self,
        actor,
        critic,
        storage,
        estimator_learning_rate: float = 1e-3,
        velocity_group: str = "estimator",
        next_obs_group: str = "proprio",
        **kwargs,
    ):
        super().__init__(actor, critic, storage, **kwargs)
        if not hasattr(actor, "estimator"):
            raise ValueError("EstimatorPPO needs an actor with an 'estimator' (e.g. DreamWaQActor)")
        self.velocity_group = velocity_group
        self.next_obs_group = next_obs_group
        self.estimator_optimizer = torch.optim.Adam(actor.estimator.parameters(), lr=estimator_learning_rate)

    def estimator_loss(self, history: torch.Tensor, velocity: torch.Tensor, next_obs: torch.Tensor) -> dict:
        return self._raw_actor.estimator.loss(self._raw_actor.obs_normalizer(history), velocity, next_obs)

    def update_estimator(self) -> dict[str, float]:
        actor = self._raw_actor
        history, velocity, next_obs = estimator_dataset(
            self.storage, actor.history(self.storage.observations), self.velocity_group, self.next_obs_group
        )
        totals: dict[str, float] = {}
        count = 0
        for _ in range(self.num_learning_epochs):
            for idx in minibatch_indices(history.shape[0], self.num_mini_batches, history.device):
                losses = self.estimator_loss(history[idx], velocity[idx], next_obs[idx])
                self.estimator_optimizer.zero_grad()
                losses["total"].backward()
                if self.is_multi_gpu:
                    self._reduce_estimator_gradients()
                torch.nn.utils.clip_grad_norm_(actor.estimator.parameters(), self.max_grad_norm)
                self.estimator_optimizer.step()
                for key, value in losses.items():
                    totals[key] = totals.get(key, 0.0) + value.item()
                count += 1
        return {f"estimator_{k}": v / max(count, 1) for k, v in totals.items()}

    def _reduce_estimator_gradients(self) -> None:
        from rsl_rl.utils import reduce_gradients_in_buckets

        reduce_gradients_in_buckets(self._raw_actor.estimator.parameters(), self.gpu_world_size, self.grad_reduce_bucket_mb)

    def update(self) -> dict[str, float]:
        estimator_losses = self.update_estimator()
        losses = super().update()
        losses.update(estimator_losses)
        return losses

    def save(self) -> dict:
        saved = super().save()
        saved["estimator_optimizer_state_dict"] = self.estimator_optimizer.state_dict()
        return saved

    def load(self, loaded_dict: dict, load_cfg: dict | None, strict: bool) -> bool:
        result = super().load(loaded_dict, load_cfg, strict)
        if (load_cfg is None or load_cfg.get("optimizer")) and "estimator_optimizer_state_dict" in loaded_dict:
            self.estimator_optimizer.load_state_dict(loaded_dict["estimator_optimizer_state_dict"])
        return result
