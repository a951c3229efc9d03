"""How well the base velocity can be read from a policy's own observation history: roll a run's policy out as
trained, fit a plain MLP from the last H observation frames (noisy, as the actor sees them, or clean) to the true
base velocity, and test it on held-out envs and on flat-ground walks at fixed joint dampings. Against
``estimator_check.py`` (the run's CENet on the same conditions) this tells an information limit of the observation
from a limit of the estimator's training: an offline fit that follows the speed the damping gives, where CENet does
not, means the observation carries it.

``--models`` picks the estimators fitted on each history: ``mlp`` (the plain MLP), ``cenet`` (the project's CENet
with DreamWaQ's loss: velocity MSE, o_{t+1} reconstruction from the same code, beta-KL on the latent) and
``cenet_detached`` (CENet whose decoder reads the velocity estimate detached). Fitted offline on the same rollouts,
CENet against the MLP separates its loss from its training alongside PPO.

Usage: python tools/experiments/estimator_capacity.py [--envs 128] [--steps 1500] [--histories 1,5,10,20]
           [--damping 0,2,4] [--epochs 30] [--models mlp] [--frames noisy,clean] [--rollouts NPZ] [--seed 0]
           [--set KEY=VALUE ...] OUT_CSV RUN
``--frames`` also takes ``noisy_odometry`` and ``clean_odometry``: the frames with each leg's odometry velocity.
``--rollouts NPZ`` keeps the rollouts: written after collecting them, read instead of collecting when it exists.
Writes one row per (model, frames, history) to OUT_CSV and prints them.
"""

from __future__ import annotations

import argparse
import math
import os
import sys

import numpy as np

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from leg_odometry import add_leg_odometry  # noqa: E402
from walk_vs_damping import parse_dampings  # noqa: E402

__all__ = ["FRAMES", "MODELS", "collect", "error_stats", "fit_cenet", "fit_estimator", "histories", "load_rollouts", "main",
           "save_rollouts"]

SKIP_STEPS = 50
"""Policy steps of each rollout left out (the starts from standstill)."""
FLAT_COMMAND = 1.0
"""v_x of the flat-ground walks [m/s]."""
MODELS = ("mlp", "cenet", "cenet_detached")
"""The estimators ``--models`` can fit."""
FRAMES = ("noisy", "clean", "noisy_odometry", "clean_odometry")
"""The frame kinds ``--frames`` can fit on: as the actor sees them, without noise, and either with each leg's
odometry velocity appended (``leg_odometry.py``)."""


def collect(run: str, overrides: list[str], steps: int, command: float | None = None, cenet: bool = False,
            feed=None) -> dict[str, np.ndarray]:
    """Roll the run's deterministic policy out in its env with ``overrides``: per step (steps, envs, ...) the newest
    observation frame as the actor sees it (``noisy``) and without noise (``clean``), the base velocity in the base
    frame (``velocity``, m/s) and whether the frame starts an episode (``fresh``); with ``cenet`` also the actor's CENet
    velocity estimate (``cenet``, m/s). ``command``: a fixed v_x [m/s]. ``feed(estimate, env, obs)``: the velocity
    [m/s] (envs, 3) the actor acts on instead of CENet's estimate, from CENet's estimate, the env after its last step
    and the observation the actor reads; called once per step, so it may keep state, and recorded as ``fed``
    (``cenet`` stays CENet's own).

    Raises ValueError naming the run if ``cenet`` or ``feed`` is asked of a policy without CENet (``estimator``)."""
    import torch
    from tensordict import TensorDict

    from hfplp_newton.rl.policy import load_policy, load_run_config
    from hfplp_newton.tasks import make_env

    cfg, path = load_run_config(run, overrides, "cpu")
    env = make_env(cfg, "cpu")
    policy, runner = load_policy(cfg, path, env, "cpu")
    actor = runner.alg.actor
    if (cenet or feed is not None) and not hasattr(actor, "estimator"):
        raise ValueError(f"{run!r}: its policy has no CENet velocity estimator (a DreamWaQ task has one)")
    estimator = getattr(actor, "estimator", None)
    fed_now = []  # this step's fed velocity, which the actor's CENet carries
    if feed is not None:
        actor.estimator = fed_estimator(estimator, lambda estimate: fed_now[-1])
    if command is not None:
        env.commands_manager.set_fixed(torch.tensor([command, 0.0, 0.0]))
    obs = env.reset()
    frame = obs["proprio"].shape[1]
    out = {k: [] for k in ("noisy", "clean", "velocity", "fresh", *(("cenet",) if cenet else ()),
                           *(("fed",) if feed is not None else ()))}
    done = torch.ones(env.num_envs, dtype=torch.bool)
    with torch.inference_mode():
        for _ in range(steps):
            td = TensorDict(dict(obs), batch_size=[env.num_envs])
            for key, value in (("noisy", obs["policy"][:, -frame:]), ("clean", obs["proprio"]),
                               ("velocity", env.base_lin_vel), ("fresh", done)):
                out[key].append(value.clone())
            if cenet or feed is not None:
                estimate = estimator(actor.obs_normalizer(actor.history(td)))[:, :3]
                if cenet:
                    out["cenet"].append(estimate.clone())
                if feed is not None:
                    fed_now[:] = [feed(estimate, env, obs).clone()]
                    out["fed"].append(fed_now[-1])
            obs, _, done, _ = env.step(policy(td))
    return {k: torch.stack(v).numpy() for k, v in out.items()}


def fed_estimator(cenet, velocity):
    """CENet whose code carries ``velocity(estimate)`` [m/s] in place of its velocity estimate (latent kept)."""
    import torch.nn as nn

    class FedEstimator(nn.Module):
        def __init__(self):
            super().__init__()
            self.cenet = cenet

        def forward(self, history):
            code = self.cenet(history).clone()
            code[:, :3] = velocity(code[:, :3])
            return code

    return FedEstimator()


def save_rollouts(path: str, trained: dict, flats: dict[float, dict]) -> None:
    """Write ``collect``'s as-trained rollout and flat walks (damping -> rollout) to one .npz, atomically."""
    arrays = {f"trained/{k}": v for k, v in trained.items()}
    for damping, flat in flats.items():
        arrays.update({f"flat/{damping!r}/{k}": v for k, v in flat.items()})
    tmp = path + ".part.npz"
    np.savez_compressed(tmp, **arrays)
    os.replace(tmp, path)


def load_rollouts(path: str) -> tuple[dict, dict[float, dict]]:
    """What :func:`save_rollouts` wrote: (as-trained rollout, damping -> flat walk)."""
    trained, flats = {}, {}
    with np.load(path) as data:
        for name in data.files:
            parts = name.split("/")
            if parts[0] == "trained":
                trained[parts[1]] = data[name]
            else:
                flats.setdefault(float(parts[1]), {})[parts[2]] = data[name]
    return trained, dict(sorted(flats.items()))


def histories(frames: np.ndarray, fresh: np.ndarray, length: int) -> np.ndarray:
    """(steps, envs, frame) -> (steps, envs, length * frame): each step's last ``length`` frames, oldest first, with
    the frames from before an episode's start replaced by its first frame (as the env fills a fresh history)."""
    steps, envs, _ = frames.shape
    start = np.zeros((steps, envs), dtype=np.int64)
    last = np.zeros(envs, dtype=np.int64)
    for t in range(steps):
        last = np.where(fresh[t], t, last)
        start[t] = last
    index = np.maximum(np.arange(steps)[:, None, None] - np.arange(length)[None, None, ::-1], start[:, :, None])
    return frames[index, np.arange(envs)[None, :, None]].reshape(steps, envs, -1)


def error_stats(estimate: np.ndarray, true: np.ndarray) -> tuple[float, float]:
    """(rms error, R²) of ``estimate`` against ``true`` (same shape, one axis); R² is NaN where ``true`` is constant."""
    mse = float(((estimate - true) ** 2).mean())
    var = float(true.var())
    return math.sqrt(mse), 1.0 - mse / var if var > 0 else float("nan")


def _fit(net, loss_of, arrays: list[np.ndarray], epochs: int, seed: int):
    """Adam (lr 1e-3, batches of 1024) on ``loss_of(x_normalized, *rest)`` over the rows of ``arrays`` (x first,
    standardized by its own mean and std); returns the function from raw x (samples, d) to ``net``'s velocity."""
    import torch

    gen = torch.Generator().manual_seed(seed)
    tensors = [torch.as_tensor(a, dtype=torch.float32) for a in arrays]
    mean, std = tensors[0].mean(0), tensors[0].std(0) + 1e-4
    opt = torch.optim.Adam(net.parameters(), lr=1e-3)
    for _ in range(epochs):
        perm = torch.randperm(len(tensors[0]), generator=gen)
        for i in range(0, len(perm), 1024):
            batch = perm[i:i + 1024]
            loss = loss_of((tensors[0][batch] - mean) / std, *(t[batch] for t in tensors[1:]))
            opt.zero_grad()
            loss.backward()
            opt.step()

    def estimate(z: np.ndarray) -> np.ndarray:
        with torch.no_grad():
            return net((torch.as_tensor(z, dtype=torch.float32) - mean) / std)[:, :3].numpy()

    return estimate


def fit_estimator(x: np.ndarray, y: np.ndarray, epochs: int, seed: int):
    """An MLP (256, 128, ELU) fitted by Adam to map ``x`` (samples, d) to ``y`` (samples, 3) under MSE; returns a
    function from (samples, d) to (samples, 3)."""
    import torch
    from torch import nn

    torch.manual_seed(seed)
    net = nn.Sequential(nn.Linear(x.shape[1], 256), nn.ELU(), nn.Linear(256, 128), nn.ELU(), nn.Linear(128, 3))
    return _fit(net, lambda xb, yb: (net(xb) - yb).square().mean(), [x, y], epochs, seed)


def fit_cenet(x: np.ndarray, y: np.ndarray, next_frame: np.ndarray, epochs: int, seed: int, detach_velocity: bool):
    """The project's CENet (DreamWaQ's sizes: encoder (128, 64), latent 16, beta 1) fitted by Adam with its own loss
    on histories ``x`` (samples, d), velocities ``y`` (samples, 3) and next frames (samples, frame); returns a function
    from (samples, d) to its velocity estimate (samples, 3), the encoder's mean as the policy reads it."""
    import torch

    from hfplp_newton.rl.models import CENet

    torch.manual_seed(seed)
    net = CENet(x.shape[1], next_frame.shape[1], detach_velocity=detach_velocity)
    return _fit(net, lambda xb, yb, nb: net.loss(xb, yb, nb)["total"], [x, y, next_frame], epochs, seed)


def fit_model(model: str, x: np.ndarray, y: np.ndarray, next_frame: np.ndarray, epochs: int, seed: int):
    """The estimator ``model`` (one of :data:`MODELS`) fitted on (x, y, next frame) rows."""
    if model == "mlp":
        return fit_estimator(x, y, epochs, seed)
    return fit_cenet(x, y, next_frame, epochs, seed, detach_velocity=model == "cenet_detached")


def capacity_rows(trained: dict, flats: dict[float, dict], lengths: list[int], epochs: int, seed: int,
                  models: tuple[str, ...] = ("mlp",), frames: tuple[str, ...] = ("noisy", "clean")) -> list[dict]:
    """Per frame kind, history length and model: the fit's rms error on the held-out fifth of the envs (as trained)
    and its mean v_x estimate against the true mean on each flat walk (damping -> its ``collect``). The fits use the
    steps whose next step is in the same episode (the CENet's reconstruction target is the next clean frame)."""
    rows = []
    for kind, length in ((k, n) for k in frames for n in lengths):  # the histories once, for every model
        x = histories(trained[kind], trained["fresh"], length)[SKIP_STEPS:-1]
        y = trained["velocity"][SKIP_STEPS:-1]
        nxt = trained["clean"][SKIP_STEPS + 1:]
        keep = ~trained["fresh"][SKIP_STEPS + 1:]
        train = max(1, int(0.8 * x.shape[1]))
        fit = keep[:, :train]
        held_x = x[:, train:] if train < x.shape[1] else x[:, :train]  # one env: tested on what it fitted
        held_y = y[:, train:] if train < x.shape[1] else y[:, :train]
        flat_x = {d: histories(flat[kind], flat["fresh"], length)[2 * SKIP_STEPS:] for d, flat in flats.items()}
        for model in models:
            estimate = fit_model(model, x[:, :train][fit], y[:, :train][fit], nxt[:, :train][fit], epochs, seed)
            held = estimate(held_x.reshape(-1, x.shape[2]))
            rms_vx, r2_vx = error_stats(held[:, 0], held_y[..., 0].reshape(-1))
            row = {"model": model, "frames": kind, "history": length, "rms_vx_mps": rms_vx,
                   "rms_vy_mps": error_stats(held[:, 1], held_y[..., 1].reshape(-1))[0], "r2_vx": r2_vx}
            for damping, flat in flats.items():
                fx = flat_x[damping]
                row[f"flat_d{damping:g}_true_vx"] = float(flat["velocity"][2 * SKIP_STEPS:, :, 0].mean())
                row[f"flat_d{damping:g}_estimate_vx"] = float(estimate(fx.reshape(-1, fx.shape[2]))[:, 0].mean())
            rows.append(row)
    return rows


def main(argv: list[str]) -> int:
    from hfplp_newton.evaluation.common import save_csv
    from hfplp_newton.evaluation.rollout import nominal_overrides

    p = argparse.ArgumentParser(prog="estimator_capacity.py", description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--envs", type=int, default=128, help="envs of the as-trained rollout (default: %(default)s)")
    p.add_argument("--steps", type=int, default=1500, help="policy steps of the as-trained rollout (default: %(default)s)")
    p.add_argument("--histories", default="1,5,10,20", help="history lengths to fit [frames] (default: %(default)s)")
    p.add_argument("--damping", default="0,2,4", help="joint dampings of the flat walks [N·m·s/rad] (default: %(default)s)")
    p.add_argument("--epochs", type=int, default=30, help="passes over the fitting data (default: %(default)s)")
    p.add_argument("--models", default="mlp", help=f"estimators to fit, of {','.join(MODELS)} (default: %(default)s)")
    p.add_argument("--frames", default="noisy,clean", help=f"frame kinds to fit on, of {','.join(FRAMES)} (default: %(default)s)")
    p.add_argument("--rollouts", metavar="NPZ", help="keep the rollouts here; read them when it exists")
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--set", action="append", default=[], metavar="KEY=VALUE",
                   help="config override of the as-trained rollout (repeatable), e.g. env.commands.lin_vel_x=[-1.5,1.5]")
    p.add_argument("out", metavar="OUT_CSV")
    p.add_argument("run", metavar="RUN")
    args = p.parse_args(argv)
    for name in ("envs", "epochs"):
        if getattr(args, name) < 1:
            p.error(f"--{name} must be at least 1, got {getattr(args, name)}")
    if args.steps <= 2 * SKIP_STEPS:
        p.error(f"--steps must be above {2 * SKIP_STEPS}, got {args.steps}")
    try:
        lengths = [int(h) for h in args.histories.split(",")]
    except ValueError:
        lengths = [0]
    if min(lengths) < 1:
        p.error(f"--histories takes comma-separated lengths >= 1, got {args.histories!r}")
    try:
        dampings = parse_dampings(args.damping, "--damping")
    except ValueError as err:
        p.error(str(err))
    models = tuple(args.models.split(","))
    if not set(models) <= set(MODELS):
        p.error(f"--models takes names of {','.join(MODELS)}, got {args.models!r}")
    frames = tuple(args.frames.split(","))
    if not set(frames) <= set(FRAMES):
        p.error(f"--frames takes names of {','.join(FRAMES)}, got {args.frames!r}")
    if not os.path.exists(args.run):
        print(f"estimator_capacity.py: error: no run folder or checkpoint {args.run!r}", file=sys.stderr)
        return 2
    if args.rollouts and os.path.exists(args.rollouts):
        trained, flats = load_rollouts(args.rollouts)
    else:
        try:
            trained = collect(args.run, [f"env.num_envs={args.envs}", *args.set], args.steps)
        except ValueError as err:  # a bad --set (ConfigError) names the key or value
            print(f"estimator_capacity.py: error: {err}", file=sys.stderr)
            return 2
        flat_steps = 4 * SKIP_STEPS + 200
        flats = {d: collect(args.run, [*nominal_overrides(16, 0), f"env.domain_rand.joint_damping=[{d},{d}]"],
                            flat_steps, command=FLAT_COMMAND) for d in dampings}
        if args.rollouts:
            save_rollouts(args.rollouts, trained, flats)
    odometry = {k.removesuffix("_odometry") for k in frames if k.endswith("_odometry")}
    if odometry:
        add_leg_odometry(args.run, [trained, *flats.values()], odometry)
    rows = capacity_rows(trained, flats, lengths, args.epochs, args.seed, models, frames)
    save_csv(args.out, rows)
    for r in rows:
        flat = "; ".join(f"damping {d:g}: true {r[f'flat_d{d:g}_true_vx']:.2f}, estimate {r[f'flat_d{d:g}_estimate_vx']:.2f}"
                         for d in dampings)
        print(f"{r['model']:14s} {r['frames']:5s} H={r['history']:2d}: held-out rms v_x {r['rms_vx_mps']:.3f} m/s (R2 {r['r2_vx']:.3f}), "
              f"v_y {r['rms_vy_mps']:.3f} | flat {FLAT_COMMAND:g} m/s, {flat}", flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
