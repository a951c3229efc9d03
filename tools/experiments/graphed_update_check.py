"""The graphed PPO update (``train.graphed_update``, issue 19 item 2) against rsl-rl's own, on one rollout.

1. Correctness: from the same state (models, Adam's moments, the rollout in storage, the RNG), one update each way;
   the largest parameter difference, the learning rates and the losses of the two. Against it, rsl-rl's own update
   run again (``eager_repeat``: is it deterministic?) and run with its learning rate one float32 ulp higher
   (``eager_ulp``: Adam turns a gradient that rounding dominates into a full step of either sign, and TF32 rounds at
   2^-11, so a one-ulp change moves some parameters by a step). Each as the largest difference and as the norm of the
   difference over the norm of rsl-rl's update (``rel``). The graphed update ``agrees`` when its ``rel`` is within
   4x the one-ulp floor (or 1e-3), or its largest difference within 1e-4 of the largest parameter.
2. Speed: the seconds of one update each way (the graph recorded once, then replayed), over ``--reps`` updates
   restored to the same state, and the seconds per minibatch.

For AuxiliaryPPO (DreamWaQ's CENet, DAAC's DO) both ways end with the auxiliary network's update, eager in both unless
``--auxiliary`` makes the graphed way's the graphed one (``train.graphed_auxiliary_update``); the auxiliary network's
weights are restored and compared with the rest.

Both ways use fused Adam (``train.fused_optimizer``), as the graphed update needs it; ``--tf32`` runs both with the
TF32 update. On the CPU the graphed update runs its steps eagerly (a smoke run of this script).

Usage:
    python tools/experiments/graphed_update_check.py --task hfplp --num-envs 16384 --steps-per-env 12 --json out.json
    python tools/experiments/graphed_update_check.py --task hfplp_daac --auxiliary --set base=... --json out.json
"""

from __future__ import annotations

import argparse
import contextlib
import json
import statistics
import time

import torch

__all__ = ["agrees", "main", "restore", "snapshot", "update_difference"]

_STORAGE = ("actions", "rewards", "dones", "values", "actions_log_prob", "returns", "advantages")


def _optimizers(alg) -> dict:
    """PPO's Adam and, for AuxiliaryPPO (DreamWaQ's CENet, DAAC's DO), the auxiliary network's own."""
    aux = getattr(alg, "auxiliary_optimizer", None)
    return {"adam": alg.optimizer, **({"auxiliary_adam": aux} if aux is not None else {})}


def _models(alg) -> dict:
    """The networks an update trains: the actor, the critic and AuxiliaryPPO's auxiliary network."""
    aux = getattr(alg, "auxiliary", None)
    return {"actor": alg.actor, "critic": alg.critic, **({"auxiliary": aux} if aux is not None else {})}


def snapshot(alg) -> dict:
    """Copies of what one update reads and writes: models, the optimizers' state, the rollout storage, the RNG."""
    s = alg.storage
    return {
        **{name: {k: v.clone() for k, v in model.state_dict().items()} for name, model in _models(alg).items()},
        **{name: {id(p): {k: v.clone() for k, v in st.items() if torch.is_tensor(v)} for p, st in opt.state.items()}
           for name, opt in _optimizers(alg).items()},
        "observations": s.observations.clone(),
        "storage": {n: getattr(s, n).clone() for n in _STORAGE},
        "distribution_params": tuple(p.clone() for p in s.distribution_params),
        "step": s.step,
        "learning_rate": alg.learning_rate,
        "rng": torch.get_rng_state(),
        "cuda_rng": torch.cuda.get_rng_state_all() if torch.cuda.is_available() else None,
    }


def restore(alg, snap: dict) -> None:
    """Put ``snap`` back in place (same storages: a recorded graph stays valid)."""
    for name, model in _models(alg).items():
        model.load_state_dict(snap[name])
    for name, opt in _optimizers(alg).items():
        for p, st in opt.state.items():
            for k, v in snap[name][id(p)].items():
                st[k].copy_(v)
    s = alg.storage
    with torch.inference_mode():  # the runner filled the storage in inference mode
        s.observations.update_(snap["observations"])
        for n in _STORAGE:
            getattr(s, n).copy_(snap["storage"][n])
        for dst, src in zip(s.distribution_params, snap["distribution_params"]):
            dst.copy_(src)
    s.step = snap["step"]
    alg.learning_rate = snap["learning_rate"]
    for g in alg.optimizer.param_groups:
        g["lr"] = snap["learning_rate"]
    torch.set_rng_state(snap["rng"])
    if snap["cuda_rng"] is not None:
        torch.cuda.set_rng_state_all(snap["cuda_rng"])


def _params(alg) -> list[torch.Tensor]:
    return [p.detach().clone() for model in _models(alg).values() for p in model.parameters()]


def update_difference(start: list[torch.Tensor], want: list[torch.Tensor], got: list[torch.Tensor]) -> dict:
    """How far ``got`` lands from ``want``, two updates from the parameters ``start``: the largest difference and
    ``rel``, the norm of the difference over the norm of ``want``'s update (0 when that update is 0)."""
    diff = max(float((a - b).abs().max()) for a, b in zip(want, got))
    gap = sum(float((a - b).double().pow(2).sum()) for a, b in zip(want, got)) ** 0.5
    step = sum(float((a - s).double().pow(2).sum()) for a, s in zip(want, start)) ** 0.5
    return {"max": diff, "rel": gap / step if step > 0 else 0.0}


def agrees(graphed: dict, ulp_floor: dict, max_param: float) -> bool:
    """The gate of tools/experiments/device_stage1_call.sh (see the module's docstring)."""
    return graphed["rel"] <= max(4.0 * ulp_floor["rel"], 1e-3) or graphed["max"] <= 1e-4 * max_param


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--task", default="hfplp")
    p.add_argument("--num-envs", type=int, default=4096)
    p.add_argument("--steps-per-env", type=int, default=24)
    p.add_argument("--reps", type=int, default=10, help="timed updates each way")
    p.add_argument("--tf32", action="store_true", help="both ways with the TF32 update")
    p.add_argument("--auxiliary", action="store_true",
                   help="the graphed way's auxiliary update graphed too (train.graphed_auxiliary_update)")
    p.add_argument("--device", default="cuda:0")
    p.add_argument("--json", default=None)
    p.add_argument("--set", dest="overrides", action="append", default=[], metavar="KEY=VALUE")
    args = p.parse_args(argv)
    if args.reps < 1:
        p.error(f"--reps must be 1 or more, got {args.reps}")

    from hfplp_newton.config import load_task
    from hfplp_newton.io import atomic_write_json
    from hfplp_newton.rl.graphed_auxiliary import GraphedAuxiliaryUpdate
    from hfplp_newton.rl.graphed_update import GraphedPPOUpdate
    from hfplp_newton.rl.runner import make_runner, seed_rngs
    from hfplp_newton.tasks import make_env

    cuda = args.device.startswith("cuda")
    sets = [f"env.num_envs={args.num_envs}", f"train.num_steps_per_env={args.steps_per_env}",
            "train.fused_optimizer=true", "train.check_for_nan=false",
            f"env.sim.capture_env_step={str(cuda).lower()}", *args.overrides]
    cfg = load_task(args.task, sets)
    seed_rngs(1)
    env = make_env(cfg, args.device)
    runner = make_runner(cfg, env, args.device, log_dir=None, tensorboard=False, verbose=False)
    alg = runner.alg
    plain_update = alg.update
    held: list[dict] = []

    def keep_second(update=plain_update):  # the second update's state: Adam has its moments by then
        if len(held) == 1:
            held.append(snapshot(alg))
            raise KeyboardInterrupt  # stop before that update runs
        held.append({})
        return update()

    alg.update = keep_second
    with contextlib.suppress(KeyboardInterrupt):
        runner.learn(num_learning_iterations=2)
    snap = held[1]
    graphed = GraphedPPOUpdate(alg)
    auxiliary = GraphedAuxiliaryUpdate(alg) if args.auxiliary else getattr(alg, "update_auxiliary", None)

    def graphed_update():  # as train.graphed_update runs it (graph_update): then the auxiliary network's update
        return {**graphed(), **(auxiliary() if auxiliary is not None else {})}

    sync = torch.cuda.synchronize if cuda else (lambda: None)
    tf32 = torch.backends.cuda.matmul.allow_tf32
    torch.backends.cuda.matmul.allow_tf32 = args.tf32

    def timed(update) -> tuple[float, dict]:
        restore(alg, snap)
        sync()
        t = time.perf_counter()
        losses = update()
        sync()
        return time.perf_counter() - t, losses

    try:
        restore(alg, snap)
        start_params = _params(alg)
        _, eager_losses = timed(plain_update)
        eager_params, eager_lr = _params(alg), alg.learning_rate
        timed(plain_update)
        repeat_params = _params(alg)
        ulp_snap = dict(snap, learning_rate=float(torch.nextafter(torch.tensor(snap["learning_rate"], dtype=torch.float32),
                                                                   torch.tensor(1.0))))
        restore(alg, ulp_snap)
        plain_update()
        sync()
        ulp_params = _params(alg)
        _, graphed_losses = timed(graphed_update)  # warm-up minibatches, the recording, the replays
        graphed_params, graphed_lr = _params(alg), alg.learning_rate
        eager_s = [timed(plain_update)[0] for _ in range(args.reps)]
        graphed_s = [timed(graphed_update)[0] for _ in range(args.reps)]
    finally:
        torch.backends.cuda.matmul.allow_tf32 = tf32
    minibatches = alg.num_learning_epochs * alg.num_mini_batches
    versus = {name: update_difference(start_params, eager_params, params)
              for name, params in (("graphed", graphed_params), ("eager_repeat", repeat_params), ("eager_ulp", ulp_params))}
    scale = max(float(a.abs().max()) for a in eager_params)
    result = {
        "task": args.task, "device": torch.cuda.get_device_name() if cuda else "cpu", "num_envs": args.num_envs,
        "steps_per_env": args.steps_per_env, "minibatches": minibatches, "tf32": args.tf32,
        "auxiliary": "graphed" if args.auxiliary else ("eager" if auxiliary is not None else "none"),
        "recordings": graphed.captures,
        **({"auxiliary_recordings": auxiliary.captures} if args.auxiliary else {}),
        "max_param_diff": versus["graphed"]["max"], "max_param": scale, "versus_eager": versus,
        "agrees": agrees(versus["graphed"], versus["eager_ulp"], scale),
        "learning_rate": {"eager": eager_lr, "graphed": graphed_lr},
        "losses": {"eager": eager_losses, "graphed": graphed_losses},
        "update_s": {"eager": statistics.median(eager_s), "graphed": statistics.median(graphed_s)},
        "update_s_all": {"eager": eager_s, "graphed": graphed_s},
    }
    result["minibatch_ms"] = {k: 1e3 * v / minibatches for k, v in result["update_s"].items()}
    result["speedup"] = result["update_s"]["eager"] / result["update_s"]["graphed"]
    print(json.dumps({k: v for k, v in result.items() if k != "update_s_all"}, indent=1))
    if args.json:
        atomic_write_json(args.json, result)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
