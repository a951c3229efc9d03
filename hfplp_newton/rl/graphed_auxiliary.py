"""AuxiliaryPPO's update of its auxiliary network (DAAC's DO, DreamWaQ's CENet) replayed as one CUDA graph per
minibatch (issue 19).

Stage 2's learning phase at 16384 envs x 12 steps takes 0.157 s an iteration on an H200 against stage 1's 0.068 s
with the graphed PPO update (``docs/benchmarks.md``, 2026-12-25 08:55): the difference is the DO's eager update, 20
minibatches of a forward, a backward, the clipping and Adam, each about 160 dispatcher ops (counted on the CPU), some
3,200 launches an update that the host issues one by one. :class:`GraphedAuxiliaryUpdate`
makes ``AuxiliaryPPO.update_auxiliary`` step for step (the same rows, the same random minibatch split, the same
losses summed in the same order) with the minibatch gathered into static tensors and the losses read once per
update; on CUDA it replays one recorded minibatch (:class:`~hfplp_newton.rl.graphed_update.MinibatchReplay`). On the
CPU it runs the same steps eagerly, which is what the tests compare with the eager update.

A recording holds the minibatch's row count: DAAC's dataset has one row per rollout step, so one recording serves
the whole run; DreamWaQ's drops the steps that end an episode, so its count, and with it the recording, changes from
one update to the next (each update then warms up and records once, and replays the rest of its minibatches).
"""

from __future__ import annotations

import torch
from torch import nn

from hfplp_newton.rl.graphed_update import MinibatchReplay, check_fused_adam, optimizer_key
from hfplp_newton.rl.ppo import minibatch_indices

__all__ = ["GraphedAuxiliaryUpdate", "graph_auxiliary_update"]


class GraphedAuxiliaryUpdate(MinibatchReplay):
    """``alg.update_auxiliary()`` of an :class:`~hfplp_newton.rl.ppo.AuxiliaryPPO` whose auxiliary optimizer is
    fused Adam, with one replayed graph per minibatch.

    Raises:
        ValueError: If ``alg`` has no auxiliary network, trains on several GPUs, or its auxiliary optimizer is not
            fused Adam.
    """

    def __init__(self, alg):
        if getattr(alg, "auxiliary", None) is None:
            raise ValueError("train.graphed_auxiliary_update needs an actor with an auxiliary network (DreamWaQ's "
                             "CENet, DAAC's DO); this task's actor has none")
        if alg.is_multi_gpu:
            raise ValueError("train.graphed_auxiliary_update does not support multi-GPU training")
        check_fused_adam(alg.auxiliary_optimizer, "train.graphed_auxiliary_update", "the auxiliary optimizer")
        super().__init__(alg.device)
        self.alg = alg
        self.rows: list[torch.Tensor] | None = None  # the minibatch the recording reads
        self.names: list[str] | None = None  # the loss dict's keys, in its order
        self.sums: torch.Tensor | None = None

    def optimizer(self) -> torch.optim.Optimizer:
        return self.alg.auxiliary_optimizer

    def step(self) -> None:
        """One minibatch of ``AuxiliaryPPO.update_auxiliary`` on the static rows, with no host read."""
        alg = self.alg
        losses = alg._raw_actor.auxiliary_loss(*self.rows)
        alg.auxiliary_optimizer.zero_grad()
        losses["total"].backward()
        nn.utils.clip_grad_norm_(alg.auxiliary.parameters(), alg.max_grad_norm)
        alg.auxiliary_optimizer.step()
        if self.sums is None:  # the first minibatch, always eager: it names the losses
            self.names = list(losses)
            self.sums = torch.zeros(len(self.names), device=losses["total"].device)
        for i, name in enumerate(self.names):  # added one by one, in the eager update's order and precision
            self.sums[i] += losses[name].detach()

    def __call__(self) -> dict[str, float]:
        alg = self.alg
        rows = alg._raw_actor.auxiliary_dataset(alg.storage)
        if self.sums is not None:
            self.sums.zero_()
        count = 0
        for _ in range(alg.num_learning_epochs):
            for idx in minibatch_indices(rows[0].shape[0], alg.num_mini_batches, rows[0].device):
                self._load(rows, idx)
                self._run()
                count += 1
        if self.sums is None:
            return {}
        return {f"auxiliary_{k}": v / max(count, 1) for k, v in zip(self.names, self.sums.tolist())}

    def _load(self, rows, idx) -> None:
        """Gather the minibatch ``idx`` of ``rows`` into the static tensors (made anew when a shape changes)."""
        wanted = [((idx.shape[0], *r.shape[1:]), r.dtype) for r in rows]
        if self.rows is None or [(tuple(r.shape), r.dtype) for r in self.rows] != wanted:
            self.rows = [r[idx] for r in rows]
            return
        for dst, src in zip(self.rows, rows):
            torch.index_select(src, 0, idx, out=dst)

    def _capture_key(self) -> tuple:
        """The auxiliary optimizer's (:func:`~hfplp_newton.rl.graphed_update.optimizer_key`), and the storages and
        shapes of the static rows: a change means a new recording."""
        return (*optimizer_key(self.alg.auxiliary_optimizer),
                tuple((r.data_ptr(), tuple(r.shape)) for r in self.rows))


def graph_auxiliary_update(alg) -> GraphedAuxiliaryUpdate:
    """Make ``alg``'s later ``update_auxiliary()`` calls (``AuxiliaryPPO.update`` and :func:`~hfplp_newton.rl.
    graphed_update.graph_update`'s update call it) a :class:`GraphedAuxiliaryUpdate`; call after
    :func:`~hfplp_newton.rl.runner.fuse_optimizers` and before ``graph_update``.

    Raises:
        ValueError: If ``alg`` has no auxiliary network or its optimizer is not fused Adam.
    """
    graphed = GraphedAuxiliaryUpdate(alg)
    alg.update_auxiliary = graphed
    alg.graphed_auxiliary_update = graphed
    return graphed
