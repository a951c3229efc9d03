"""Build rsl-rl's ``OnPolicyRunner`` from a task config; checkpoints are written atomically."""

from __future__ import annotations

import glob
import inspect
import math
import os
import re

import torch
from rsl_rl.runners import OnPolicyRunner
from rsl_rl.utils import resolve_callable

from ..config import ConfigError, TaskCfg
from ..deploy import ODOMETRY_ACTOR_GROUPS
from ..io import atomic_torch_save
from .reparam import SPEED_FEEDBACK_AXES

__all__ = [
    "AtomicCheckpointRunner",
    "find_checkpoint",
    "fuse_optimizers",
    "hold_actor",
    "list_checkpoints",
    "load_checkpoint",
    "make_runner",
    "resumable",
    "runner_config",
    "seed_rngs",
    "slim_checkpoint",
    "update_in_tf32",
    "validate_train_config",
]

# Arguments rsl-rl passes itself; a config must not set them.
_RESERVED = {
    "algorithm": {"actor", "critic", "storage", "device", "multi_gpu_cfg"},
    "actor": {"obs", "obs_groups", "obs_set", "output_dim"},
    "critic": {"obs", "obs_groups", "obs_set", "output_dim"},
}


def _accepted_args(cls) -> tuple[set[str], bool]:
    """Constructor arguments of ``cls`` and of its bases when it forwards ``**kwargs``."""
    names: set[str] = set()
    for klass in cls.__mro__:
        if "__init__" not in vars(klass):
            continue
        params = inspect.signature(klass.__init__).parameters
        names |= {p for p, v in params.items() if v.kind not in (v.VAR_POSITIONAL, v.VAR_KEYWORD) and p != "self"}
        if not any(v.kind == v.VAR_KEYWORD for v in params.values()):
            return names, False
    return names, True


COMPILE_MODES = ("", "default", "max-autotune-no-cudagraphs")
"""``train.torch_compile_mode`` values rsl-rl can run ("" leaves the models uncompiled)."""


def validate_train_config(cfg: TaskCfg) -> None:
    """Check the rsl-rl sections: known classes and only arguments those classes accept."""
    if cfg.train.torch_compile_mode not in COMPILE_MODES:
        raise ConfigError(
            f"train.torch_compile_mode must be one of {list(COMPILE_MODES)}, got {cfg.train.torch_compile_mode!r}"
            " (rsl-rl's CUDA-graph modes clash with its several forward passes per minibatch)"
        )
    if cfg.train.graphed_update and not cfg.train.fused_optimizer:
        raise ConfigError("train.graphed_update=true needs train.fused_optimizer=true (its Adam reads the learning rate"
                          " from the device), got train.fused_optimizer=false")
    if cfg.train.graphed_auxiliary_update and not cfg.train.fused_optimizer:
        raise ConfigError("train.graphed_auxiliary_update=true needs train.fused_optimizer=true (a recorded Adam step is"
                          " fused Adam's), got train.fused_optimizer=false")
    if cfg.train.graphed_update and cfg.train.torch_compile_mode:
        raise ConfigError("train.graphed_update=true records the uncompiled models; set train.torch_compile_mode=\"\""
                          f" (got {cfg.train.torch_compile_mode!r})")
    if cfg.train.critic_warmup_iterations < 0:
        raise ConfigError(f"train.critic_warmup_iterations must be 0 or more, got {cfg.train.critic_warmup_iterations}")
    gain = cfg.train.speed_feedback_gain
    if not math.isfinite(gain) or gain < 0:
        raise ConfigError(f"train.speed_feedback_gain must be a finite number >= 0, got {gain}")
    if cfg.train.speed_feedback_axes not in SPEED_FEEDBACK_AXES:
        raise ConfigError(f"train.speed_feedback_axes must be one of {list(SPEED_FEEDBACK_AXES)}, got "
                          f"{cfg.train.speed_feedback_axes!r}")
    if gain and cfg.train.obs_groups.get("actor") != ODOMETRY_ACTOR_GROUPS:
        raise ConfigError(f"train.speed_feedback_gain={gain:g} closes its loop through the odometry input: set "
                          f"train.obs_groups.actor={ODOMETRY_ACTOR_GROUPS} (got {cfg.train.obs_groups.get('actor')})")
    for section in ("algorithm", "actor", "critic"):
        data = getattr(cfg.train, section)
        if "class_name" not in data:
            raise ConfigError(f"train.{section} needs a class_name")
        try:
            cls = resolve_callable(data["class_name"])
        except (ImportError, AttributeError, ValueError) as err:
            raise ConfigError(f"train.{section}.class_name: cannot resolve {data['class_name']!r} ({err})") from err
        accepted, open_ended = _accepted_args(cls)
        for key in data:
            if key == "class_name":
                continue
            if key in _RESERVED[section]:
                raise ConfigError(f"config key 'train.{section}.{key}' is set by rsl-rl and cannot be configured")
            if key not in accepted and not open_ended:
                valid = ", ".join(sorted(accepted - _RESERVED[section]))
                raise ConfigError(f"unknown config key 'train.{section}.{key}'; {cls.__name__} accepts: {valid}")


def runner_config(cfg: TaskCfg, total_iterations: int, tensorboard: bool = True) -> dict:
    """The dict rsl-rl's runner reads, with our progress log writer plugged in."""
    t = cfg.train
    return {
        "num_steps_per_env": t.num_steps_per_env,
        "save_interval": t.save_interval,
        "obs_groups": {k: list(v) for k, v in t.obs_groups.items()},
        "algorithm": dict(t.algorithm),
        "actor": dict(t.actor),
        "critic": dict(t.critic),
        "run_name": t.run_name,
        "check_for_nan": t.check_for_nan,
        "torch_compile_mode": t.torch_compile_mode or None,
        "logger": {
            "class_name": "hfplp_newton.rl.logging:ProgressLogWriter",
            "total_iterations": total_iterations,
            "tensorboard": tensorboard,
        },
    }


class AtomicCheckpointRunner(OnPolicyRunner):
    """rsl-rl's runner, with checkpoints written through a temporary file and one rename.

    A crash mid-save then leaves the previous checkpoint intact instead of a truncated file. Under
    ``torchrun`` on CPUs (tests, laptops) the multi-GPU path runs on the gloo backend, since rsl-rl
    itself assumes NCCL and one GPU per process.
    """

    def _configure_multi_gpu(self) -> None:
        world_size = int(os.getenv("WORLD_SIZE", "1"))
        if world_size == 1 or str(self.device).startswith("cuda"):
            super()._configure_multi_gpu()
            return
        self.gpu_world_size = world_size
        self.is_distributed = True
        self.gpu_local_rank = int(os.getenv("LOCAL_RANK", "0"))
        self.gpu_global_rank = int(os.getenv("RANK", "0"))
        self.cfg["multi_gpu"] = {
            "global_rank": self.gpu_global_rank,
            "local_rank": self.gpu_local_rank,
            "world_size": world_size,
        }
        if not torch.distributed.is_initialized():
            torch.distributed.init_process_group(backend="gloo", rank=self.gpu_global_rank, world_size=world_size)

    def save(self, path: str, infos: dict | None = None) -> None:
        saved = self.alg.save()
        saved["iter"] = self.current_learning_iteration
        # the curricula's progress goes with the weights: a resumed run restarting at the initial
        # terrain levels meets terrain its policy has outgrown (or not reached) and falls for a while
        saved["infos"] = {**(infos or {}), "env_state": self.env.curriculum_state()}
        atomic_torch_save(saved, path)
        self.logger.save_model(path, self.current_learning_iteration)

    def load(self, path: str, load_cfg: dict | None = None, strict: bool = True, map_location: str | None = None) -> dict:
        """rsl-rl's load; when it loads everything (``load_cfg`` None: resuming a run), also the env's
        curricula where the checkpoint has them. Loading only the actor (play, eval) leaves the env as built.

        Raises:
            ValueError: If the saved curricula do not fit this env (another number of envs or terrain).
        """
        infos = super().load(path, load_cfg, strict, map_location)
        state = (infos or {}).get("env_state")
        if state is not None and load_cfg is None:
            try:
                self.env.load_curriculum_state(state)
            except ValueError as err:
                raise ValueError(f"{path}: cannot restore the curricula: {err}") from err
        return infos


_CKPT = re.compile(r"model_(\d+)\.pt$")


def list_checkpoints(run_dir: str) -> list[tuple[int, str]]:
    """``(iteration, path)`` of every ``model_<it>.pt`` in ``run_dir``, oldest first.

    Raises:
        FileNotFoundError: If the run directory holds no checkpoint.
    """
    found = sorted((int(m.group(1)), f) for f in glob.glob(os.path.join(run_dir, "model_*.pt")) if (m := _CKPT.search(f)))
    if not found:
        raise FileNotFoundError(f"no checkpoint (model_<iteration>.pt) in run directory {run_dir!r}")
    return found


def find_checkpoint(path: str) -> str:
    """``path`` itself if it is a checkpoint file, else the newest ``model_<it>.pt`` in that run directory."""
    if os.path.isfile(path):
        return path
    if os.path.isdir(path):
        return list_checkpoints(path)[-1][1]
    raise FileNotFoundError(f"checkpoint not found: {path!r}")


def load_checkpoint(path: str, device) -> dict:
    """Load a checkpoint, with a clear error for files that are not rsl-rl checkpoints."""
    try:
        data = torch.load(path, map_location=device, weights_only=False)
    except Exception as err:
        raise ValueError(f"cannot read checkpoint {path!r}: {err}") from err
    if not isinstance(data, dict) or "actor_state_dict" not in data:
        raise ValueError(f"{path!r} is not an rsl-rl checkpoint (no actor_state_dict)")
    return data


def resumable(path: str) -> bool:
    """Whether ``hfplp-train --resume`` can go on from the checkpoint at ``path``: a full one, with its optimizer state
    (a slim one serves evaluation and ``--fine-tune`` only)."""
    return "optimizer_state_dict" in load_checkpoint(path, "cpu")


def slim_checkpoint(src: str, dst: str, keep_critic: bool = True) -> str:
    """Copy checkpoint ``src`` to ``dst`` without the optimizer state (a third of its size).

    A slim checkpoint serves inference, evaluation, export and ``--fine-tune`` (with the critic);
    ``--resume`` needs the optimizer and refuses it. ``keep_critic=False`` keeps the actor alone.
    """
    data = load_checkpoint(src, "cpu")
    keep = {"actor_state_dict", "iter", "infos"} | ({"critic_state_dict"} if keep_critic else set())
    atomic_torch_save({k: v for k, v in data.items() if k in keep}, dst)
    return dst


def seed_rngs(seed: int) -> None:
    """Seed the global generators that rsl-rl draws from: the networks' initial weights, PPO's action
    noise and minibatch order, the random episode lengths of a start (torch, CPU and CUDA), and numpy's
    and Python's. rsl-rl seeds none of them; the env has its own generator (``env.seed``)."""
    import random

    import numpy as np

    random.seed(seed)
    np.random.seed(seed % 2**32)
    torch.manual_seed(seed)


def fuse_optimizers(alg) -> None:
    """Rebuild ``alg``'s Adam optimizers (PPO's, and AuxiliaryPPO's auxiliary one) as fused Adam, on the same
    parameters, learning rate and betas; call before the first update or a checkpoint load.

    Raises:
        ConfigError: If an optimizer is not Adam (rsl-rl's ``optimizer`` other than "adam").
    """
    for name in ("optimizer", "auxiliary_optimizer"):
        old = getattr(alg, name, None)
        if old is None:
            continue
        if type(old) is not torch.optim.Adam:
            raise ConfigError(f"train.fused_optimizer needs Adam, but alg.{name} is {type(old).__name__}")
        groups = [{k: v for k, v in g.items() if k not in ("foreach", "fused")} for g in old.param_groups]
        setattr(alg, name, torch.optim.Adam(groups, fused=True))


def hold_actor(alg, updates: int) -> None:
    """Make the next ``updates`` calls of ``alg.update()`` train the critic alone.

    The actor's parameters (its action std included; not an auxiliary network's, which learns from its own loss)
    take no gradient, and the adaptive schedule's learning rate, which a KL of zero would raise, is put back after
    each such update. ``updates`` <= 0 changes nothing.
    """
    if updates <= 0:
        return
    update = alg.update
    auxiliary = getattr(alg, "auxiliary", None)
    own = {id(p) for p in auxiliary.parameters()} if auxiliary is not None else set()
    left = [updates]

    def critic_only_update() -> dict[str, float]:
        if left[0] <= 0:
            return update()
        left[0] -= 1
        held = [p for p in alg._raw_actor.parameters() if p.requires_grad and id(p) not in own]
        learning_rate = alg.learning_rate
        for p in held:
            p.requires_grad_(False)
        try:
            return update()
        finally:
            for p in held:
                p.requires_grad_(True)
            alg.learning_rate = learning_rate
            for group in alg.optimizer.param_groups:
                group["lr"] = learning_rate

    alg.update = critic_only_update


def update_in_tf32(alg) -> None:
    """Make every later call of ``alg.update()`` compute its float32 CUDA matmuls in TF32, and put the process's
    setting back when the update returns or raises: the rollouts between updates keep full float32."""
    update = alg.update

    def tf32_update() -> dict[str, float]:
        before = torch.backends.cuda.matmul.allow_tf32
        torch.backends.cuda.matmul.allow_tf32 = True
        try:
            return update()
        finally:
            torch.backends.cuda.matmul.allow_tf32 = before

    alg.update = tf32_update


def make_runner(
    cfg: TaskCfg, env, device: str, log_dir: str | None = None, tensorboard: bool = True, verbose: bool = True
):
    """An :class:`AtomicCheckpointRunner` for ``cfg`` on a built :class:`~hfplp_newton.env.LocomotionEnv`.

    ``verbose=False`` hides rsl-rl's printout of the observation sets and models.
    """
    import contextlib
    import io

    from ..config import config_to_dict
    from ..env import LocomotionEnv
    from .episode_log import log_episodes_per_rollout
    from .sampling import sample_without_host_reads
    from .vecenv import RslRlVecEnv

    validate_train_config(cfg)
    vec_env = RslRlVecEnv(env, cfg=config_to_dict(cfg.env))
    quiet = contextlib.nullcontext() if verbose else contextlib.redirect_stdout(io.StringIO())
    with quiet:
        runner = AtomicCheckpointRunner(
            vec_env, runner_config(cfg, cfg.train.max_iterations, tensorboard), log_dir=log_dir, device=device
        )
    if cfg.train.episode_log_per_rollout:
        log_episodes_per_rollout(runner.logger)
        if isinstance(env, LocomotionEnv) and runner.alg.rnd is None:  # RND keeps rsl-rl's per-step bookkeeping
            env.log_counts_in_extras = True  # the graphed step's log waits for the rollout's one host read
    if cfg.train.host_free_sampling:
        sample_without_host_reads(runner.alg.actor)
    if cfg.train.fused_optimizer:
        fuse_optimizers(runner.alg)
    if cfg.train.graphed_auxiliary_update:  # before graph_update, whose update calls alg.update_auxiliary
        from .graphed_auxiliary import graph_auxiliary_update

        try:
            graph_auxiliary_update(runner.alg)
        except ValueError as err:
            raise ConfigError(str(err)) from err
    if cfg.train.graphed_update:
        from .graphed_update import graph_update

        try:
            graph_update(runner.alg)
        except ValueError as err:
            raise ConfigError(str(err)) from err
    if cfg.train.tf32_update:
        update_in_tf32(runner.alg)
    if isinstance(env, LocomotionEnv) and env.uses_action_mean:
        # rsl-rl samples from the actor's distribution in alg.act(); its mean is that of the step's observations
        vec_env.action_mean_source = lambda: runner.alg.actor.output_mean.detach()
    return runner
