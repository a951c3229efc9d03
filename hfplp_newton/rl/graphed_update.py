"""PPO's minibatch update replayed as one CUDA graph (issue 19 item 2).

rsl-rl's ``PPO.update`` makes some 1,300 torch op calls per minibatch (a CPU profile of HFPLP's: the actor and
critic passes, their backward, the adaptive learning rate, the clipping, Adam) and reads the device four times: the
adaptive schedule's KL test and three ``.item()`` calls. On an H200 each minibatch costs 8-9 ms whatever its size (``docs/benchmarks.md``,
2026-12-22): the host, not the arithmetic, bounds the learning phase. :class:`GraphedPPOUpdate` makes the same
update step for step with the learning rate kept on the device (a tensor that the fused Adam reads) and the losses
summed on the device, read once per update; on CUDA it records one minibatch as a graph and replays it for every
minibatch. On the CPU it runs the same steps eagerly, which is what the tests compare with rsl-rl's own update.
"""

from __future__ import annotations

import abc
import contextlib

import torch
from torch import nn

from hfplp_newton.rl.sampling import standard_normals_like

__all__ = [
    "WARMUP_MINIBATCHES",
    "GraphedPPOUpdate",
    "MinibatchReplay",
    "check_fused_adam",
    "check_graphable",
    "graph_update",
    "optimizer_key",
    "release_autograd_graph",
    "set_action_distribution",
]

WARMUP_MINIBATCHES = 3
"""Minibatches run eagerly on a side stream before a graph is recorded: PyTorch's rule for capturing a backward
pass (lazy cuBLAS and autograd state). They are real minibatches of the update, not extra steps."""


def set_action_distribution(actor, observations) -> None:
    """Set ``actor``'s action distribution at ``observations`` as ``actor(observations, stochastic_output=True)`` does.

    rsl-rl's forward then returns an action drawn with ``torch.normal(mean, std)``, which checks ``std >= 0`` on the
    host: a CUDA graph recording refuses that read (``cudaErrorStreamCaptureUnsupported``, H100, 2026-12-23). The
    update never reads the action, so the draw is made as ``randn`` of its shape instead: the same random numbers, so
    the runs keep rsl-rl's random stream.
    """
    _update_distribution(actor, observations)
    with torch.no_grad():
        standard_normals_like(actor.distribution.mean)


def release_autograd_graph(actor, observations) -> None:
    """Set ``actor``'s action distribution at ``observations`` without an autograd graph, and draw no random number.

    The distribution that an eager update leaves holds the last minibatch's graph, and with it each parameter's
    gradient accumulator, which autograd made on the stream of that update. A recording on the side stream then
    accumulates on the legacy stream and fails (``cudaErrorStreamCaptureImplicit``, H100, 2026-12-23). With no graph
    alive, the warm-up minibatches make new accumulators on the side stream, as PyTorch's rule for capturing a
    backward pass asks.
    """
    with torch.no_grad():
        _update_distribution(actor, observations)


def _update_distribution(actor, observations) -> None:
    """rsl-rl's forward of ``actor`` up to its action distribution (``MLPModel.forward`` less its draw)."""
    actor.distribution.update(actor.mlp(actor.get_latent(observations, None, None)))


def check_graphable(alg) -> None:
    """Raise ``ValueError`` naming what rsl-rl's ``alg`` uses that a graphed update does not make the same way."""
    checks = {
        "a recurrent actor or critic": alg.actor.is_recurrent or alg.critic.is_recurrent,
        "RND (algorithm.rnd_cfg)": alg.rnd is not None,
        "symmetry augmentation (algorithm.symmetry_cfg)": alg.symmetry is not None,
        "multi-GPU training": alg.is_multi_gpu,
        "mixed precision (algorithm.use_mixed_precision)": alg.use_mixed_precision,
    }
    for what, used in checks.items():
        if used:
            raise ValueError(f"train.graphed_update does not support {what}")
    check_fused_adam(alg.optimizer, "train.graphed_update", "PPO's optimizer")


def check_fused_adam(opt: torch.optim.Optimizer, setting: str, what: str) -> None:
    """Raise ``ValueError`` unless ``opt`` is fused Adam, which a recorded step needs: ``setting`` (the config key
    that asks for the recording) needs ``what`` as fused Adam."""
    if type(opt) is not torch.optim.Adam or not all(g.get("fused") for g in opt.param_groups):
        raise ValueError(
            f"{setting} needs {what} as fused Adam (train.fused_optimizer=true), got "
            f"{type(opt).__name__}(fused={opt.defaults.get('fused')})"
        )


def optimizer_key(opt: torch.optim.Optimizer) -> tuple:
    """What a recorded optimizer step holds fixed: the optimizer, which parameters take a gradient, the storages of
    the parameters and of Adam's state."""
    params = [p for g in opt.param_groups for p in g["params"]]
    states = [t for p in params for t in opt.state.get(p, {}).values() if torch.is_tensor(t)]
    return (
        id(opt),
        tuple(p.requires_grad for p in params),
        tuple(p.data_ptr() for p in params),
        tuple(t.data_ptr() for t in states),
    )


class MinibatchReplay(abc.ABC):
    """A training minibatch step (:meth:`step`: no host read) replayed as one CUDA graph.

    On CUDA the first :data:`WARMUP_MINIBATCHES` steps run eagerly on a side stream, the next is recorded there
    (with :meth:`optimizer`'s fused Adam made capturable) and every later one replays the recording, until
    :meth:`_capture_key` changes: then the warm-up and the recording start again. One side stream for the warm-up
    and the recording: autograd's gradient accumulators, which a model's output may keep alive from one minibatch to
    the next, then run on the stream that records them. On the CPU every step runs eagerly.

    A subclass gives :meth:`step`, :meth:`optimizer` and :meth:`_capture_key`; the hooks :meth:`_on_new_key`,
    :meth:`_before_capture` and :meth:`_before_replay` do nothing unless it needs them.
    """

    def __init__(self, device):
        self.use_graph = str(device).startswith("cuda")
        self.graph: torch.cuda.CUDAGraph | None = None
        self.graph_key: tuple | None = None
        self.eager_left = WARMUP_MINIBATCHES
        self.captures = 0
        self.stream = torch.cuda.Stream(device=device) if self.use_graph else None

    @abc.abstractmethod
    def step(self) -> None:
        """One minibatch on the static tensors, with no host read."""

    @abc.abstractmethod
    def optimizer(self) -> torch.optim.Optimizer:
        """The fused Adam that :meth:`step` steps."""

    @abc.abstractmethod
    def _capture_key(self) -> tuple:
        """What a recording holds fixed (e.g. :func:`optimizer_key` and the minibatch's shape)."""

    def _on_new_key(self) -> None:
        """Before the warm-up of a new recording."""

    def _before_capture(self) -> None:
        """Just before a recording."""

    def _before_replay(self) -> None:
        """Just before each replay."""

    def _run(self) -> None:
        if not self.use_graph:
            self.step()
            return
        key = self._capture_key()
        if key != self.graph_key:
            self.graph, self.graph_key, self.eager_left = None, key, WARMUP_MINIBATCHES
            self._on_new_key()
        if self.eager_left > 0:
            self.eager_left -= 1
            with self._joined_side_stream(), torch.cuda.stream(self.stream):
                self.step()
            return
        if self.graph is None:
            self._capture()
        self._before_replay()
        self.graph.replay()

    def _capture(self) -> None:
        """Record one minibatch; the recording runs nothing, so the replay that follows makes this minibatch."""
        opt = self.optimizer()
        opt.zero_grad()
        for group in opt.param_groups:
            group["capturable"] = True  # fused Adam keeps its step counts on the device
        self._before_capture()
        graph = torch.cuda.CUDAGraph()
        with self._joined_side_stream(), torch.cuda.graph(graph, stream=self.stream):
            self.step()
        self.graph = graph
        self.captures += 1

    @contextlib.contextmanager
    def _joined_side_stream(self):
        """The side stream starts after the work queued so far, and the current stream goes on after the side's."""
        self.stream.wait_stream(torch.cuda.current_stream())
        yield
        torch.cuda.current_stream().wait_stream(self.stream)


class GraphedPPOUpdate(MinibatchReplay):
    """``alg.update()`` of rsl-rl's PPO (a feed-forward actor and critic) with one replayed graph per minibatch.

    The minibatches come from rsl-rl's own generator (the same indices, drawn from the same generator) and are
    copied into static tensors that the graph reads. Per update the host reads the device once: the summed losses
    and the adaptive learning rate, which ``alg.learning_rate`` then holds as rsl-rl's update leaves it.

    A graph is recorded again when what it captured changes: the parameters that take a gradient (the critic
    warm-up freezes the actor), a parameter's or an Adam state's storage (a checkpoint load) or the minibatch size.
    A buffer that a module re-binds between updates (rsl-rl's ``EmpiricalNormalization._std``) is copied into the
    recorded tensor before each update.
    """

    def __init__(self, alg):
        check_graphable(alg)
        super().__init__(alg.device)
        self.alg = alg
        # the adaptive schedule in float64, as rsl-rl's Python float, so that the logged learning rate is rsl-rl's to
        # the bit; Adam reads its float32 copy (a fused CUDA Adam takes a float32 tensor learning rate)
        self.lr64 = torch.tensor(float(alg.learning_rate), dtype=torch.float64, device=alg.device)
        self.lr = torch.tensor(float(alg.learning_rate), dtype=torch.float32, device=alg.device)
        self.sums = torch.zeros(3, device=alg.device)  # value loss, surrogate loss, entropy
        self.batch = None
        self.pinned: list[tuple[nn.Module, str, torch.Tensor]] = []

    # ------------------------------------------------------------------ one minibatch
    def step(self) -> None:
        """One minibatch of rsl-rl's PPO update on the static batch, with no host read."""
        alg, b = self.alg, self.batch
        advantages = b.advantages
        if alg.normalize_advantage_per_mini_batch:
            with torch.no_grad():
                advantages = (advantages - advantages.mean()) / (advantages.std() + 1e-8)
        set_action_distribution(alg.actor, b.observations)
        actions_log_prob = alg.actor.get_output_log_prob(b.actions)
        values = alg.critic(b.observations, masks=None, hidden_state=None)
        distribution_params = alg.actor.output_distribution_params
        entropy = alg.actor.output_entropy
        if alg.desired_kl is not None and alg.schedule == "adaptive":
            with torch.no_grad():
                kl_mean = alg.actor.get_kl_divergence(b.old_distribution_params, distribution_params).mean()
                lowered = torch.clamp(self.lr64 / 1.5, min=1e-5)
                raised = torch.clamp(self.lr64 * 1.5, max=1e-2)
                low = (kl_mean < alg.desired_kl / 2.0) & (kl_mean > 0.0)
                self.lr64.copy_(torch.where(kl_mean > alg.desired_kl * 2.0, lowered, torch.where(low, raised, self.lr64)))
                self.lr.copy_(self.lr64)
        ratio = torch.exp(actions_log_prob - torch.squeeze(b.old_actions_log_prob))
        surrogate = -torch.squeeze(advantages) * ratio
        surrogate_clipped = -torch.squeeze(advantages) * torch.clamp(ratio, 1.0 - alg.clip_param, 1.0 + alg.clip_param)
        surrogate_loss = torch.max(surrogate, surrogate_clipped).mean()
        if alg.use_clipped_value_loss:
            value_clipped = b.values + (values - b.values).clamp(-alg.clip_param, alg.clip_param)
            value_loss = torch.max((values - b.returns).pow(2), (value_clipped - b.returns).pow(2)).mean()
        else:
            value_loss = (b.returns - values).pow(2).mean()
        entropy_mean = entropy.mean()
        loss = surrogate_loss + alg.value_loss_coef * value_loss - alg.entropy_coef * entropy_mean
        alg.optimizer.zero_grad()
        loss.backward()
        nn.utils.clip_grad_norm_(alg.actor.parameters(), alg.max_grad_norm)
        nn.utils.clip_grad_norm_(alg.critic.parameters(), alg.max_grad_norm)
        alg.optimizer.step()
        self.sums += torch.stack([value_loss, surrogate_loss, entropy_mean]).detach()

    # ------------------------------------------------------------------ the update
    def __call__(self) -> dict[str, float]:
        alg = self.alg
        self.lr64.fill_(float(alg.learning_rate))  # the critic warm-up, or a load, may have set it
        self.lr.copy_(self.lr64)
        self.sums.zero_()
        groups = alg.optimizer.param_groups
        for group in groups:
            group["lr"] = self.lr
        try:
            for batch in alg.storage.mini_batch_generator(alg.num_mini_batches, alg.num_learning_epochs):
                self._load(batch)
                self._run()
        finally:
            for group in groups:  # checkpoints (and an eager optimizer later) keep a float
                group["lr"] = float(self.lr64)
        obs = alg.storage.observations.flatten(0, 1)
        alg.actor.update_normalization(obs)
        alg.critic.update_normalization(obs)
        alg.learning_rate = float(self.lr64)
        value, surrogate, entropy = (self.sums / (alg.num_learning_epochs * alg.num_mini_batches)).tolist()
        alg.storage.clear()
        return {"value": value, "surrogate": surrogate, "entropy": entropy}

    def _load(self, batch) -> None:
        """Copy ``batch`` into the static tensors (made on the first minibatch, or when its size changes)."""
        if self.batch is None or self.batch.actions.shape != batch.actions.shape:
            self.batch = _clone_batch(batch)  # a new shape: the capture key changes with it
            return
        s = self.batch
        s.observations.update_(batch.observations)
        for name in ("actions", "values", "advantages", "returns", "old_actions_log_prob"):
            getattr(s, name).copy_(getattr(batch, name))
        for dst, src in zip(s.old_distribution_params, batch.old_distribution_params):
            dst.copy_(src)

    def optimizer(self) -> torch.optim.Optimizer:
        return self.alg.optimizer

    def _on_new_key(self) -> None:
        release_autograd_graph(self.alg.actor, self.batch.observations)

    def _before_capture(self) -> None:
        self.pin_buffers()

    def _before_replay(self) -> None:
        self._restore_pinned()

    def pin_buffers(self) -> None:
        """Remember the actor's and critic's buffers as they are now: the tensors a recording reads."""
        self.pinned = [
            (module, name, buf)
            for model in (self.alg.actor, self.alg.critic)
            for module in model.modules()
            for name, buf in module._buffers.items()
            if buf is not None
        ]

    def _restore_pinned(self) -> None:
        """Copy a buffer that a module has re-bound since :meth:`pin_buffers` into the pinned tensor, and bind that
        one again (rsl-rl's normalizer re-binds ``_std`` at every update)."""
        for module, name, recorded in self.pinned:
            current = module._buffers.get(name)
            if current is not recorded and current is not None:
                recorded.copy_(current)
                module._buffers[name] = recorded

    def _capture_key(self) -> tuple:
        """What a recording holds fixed: the optimizer's (:func:`optimizer_key`) and the minibatch shape. A change
        means a new recording."""
        return (*optimizer_key(self.alg.optimizer), tuple(self.batch.actions.shape))


def _clone_batch(batch):
    from rsl_rl.storage import RolloutStorage

    return RolloutStorage.Batch(
        observations=batch.observations.clone(),
        actions=batch.actions.clone(),
        values=batch.values.clone(),
        advantages=batch.advantages.clone(),
        returns=batch.returns.clone(),
        old_actions_log_prob=batch.old_actions_log_prob.clone(),
        old_distribution_params=tuple(p.clone() for p in batch.old_distribution_params),
    )


def graph_update(alg) -> GraphedPPOUpdate:
    """Make every later ``alg.update()`` a :class:`GraphedPPOUpdate`, followed by AuxiliaryPPO's own update of its
    auxiliary network (eager) where ``alg`` has one; call after :func:`~hfplp_newton.rl.runner.fuse_optimizers`.

    Raises:
        ValueError: If ``alg`` uses what the graphed update does not support (:func:`check_graphable`).
    """
    graphed = GraphedPPOUpdate(alg)
    auxiliary = getattr(alg, "update_auxiliary", None)

    def update() -> dict[str, float]:
        losses = graphed()
        if auxiliary is not None:
            losses.update(auxiliary())
        return losses

    alg.update = update
    alg.graphed_update = graphed
    return graphed
