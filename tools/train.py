"""Train a policy with rsl-rl PPO: HFPLP and DreamWaQ (stage 1), their -FT and DAAC variants (stage 2).

Examples:
    hfplp-train --task hfplp --num-envs 4096 --max-iterations 1500
    hfplp-train --task hfplp_ft --fine-tune logs/hfplp/<run>/model_1499.pt
    hfplp-train --task hfplp_daac --base logs/hfplp/<run>
    hfplp-train --resume logs/hfplp/<run> --max-iterations 3000
    hfplp-train --task hfplp --device cpu --num-envs 8 --max-iterations 2 --set env.terrain.kind=plane
"""

from __future__ import annotations

import argparse
import contextlib
import datetime
import io
import math
import os
import sys
import time

from hfplp_newton.config import (
    ConfigError,
    available_tasks,
    config_to_dict,
    load_task,
)

__all__ = ["chunk_iterations", "main", "parse_args", "train"]


def parse_args(argv: list[str] | None = None) -> argparse.Namespace:
    p = argparse.ArgumentParser(
        prog="hfplp-train", description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    p.add_argument("--task", default="hfplp", help=f"task name or TOML path (tasks: {', '.join(available_tasks())})")
    p.add_argument("--num-envs", type=int, default=None, help="parallel envs (default: the task's)")
    p.add_argument("--device", default="auto", help="auto | cpu | cuda | cuda:N (default: auto)")
    p.add_argument("--max-iterations", type=int, default=None, help="total PPO iterations of the run")
    p.add_argument("--seed", type=int, default=None)
    p.add_argument("--run-name", default=None, help="suffix of the run directory")
    p.add_argument("--logdir", default=None, help="root of run directories (default: the task's, 'logs')")
    p.add_argument("--resume", metavar="RUN_OR_CKPT", default=None, help="continue a run from its newest checkpoint")
    p.add_argument("--fine-tune", metavar="CKPT", default=None, help="start from a checkpoint's policy and critic")
    p.add_argument("--base", metavar="CKPT", default=None,
                   help="stage 2 (DAAC tasks): the frozen stage-1 policy (checkpoint or run directory)")
    p.add_argument("--max-minutes", type=float, default=None, help="stop (with a checkpoint) after this wall time")
    p.add_argument("--set", dest="overrides", action="append", default=[], metavar="KEY=VALUE",
                   help="override any config key, e.g. --set env.terrain.kind=heightfield (repeatable)")
    p.add_argument("--no-tensorboard", action="store_true", help="skip TensorBoard event files")
    p.add_argument("--verbose", action="store_true", help="also print rsl-rl's per-iteration block")
    return p.parse_args(argv)


def _resolve_config(args: argparse.Namespace):
    """The task config with CLI values applied; a resumed run reuses its saved config."""
    from hfplp_newton.rl.runner import find_checkpoint, resumable

    overrides = list(args.overrides)
    if args.resume:
        ckpt = find_checkpoint(args.resume)
        if not resumable(ckpt):
            raise ValueError(f"cannot resume from {ckpt!r}: a slim checkpoint (no optimizer state); use --fine-tune")
        from hfplp_newton.rl.policy import load_run_config

        cfg, _ = load_run_config(ckpt, overrides)
        run_dir = os.path.dirname(os.path.abspath(ckpt))
    else:
        ckpt, run_dir = None, None
        cfg = load_task(args.task, overrides)
    if args.num_envs is not None:
        cfg.env.num_envs = args.num_envs
    if args.seed is not None:
        cfg.env.seed = args.seed
    if args.max_iterations is not None:
        cfg.train.max_iterations = args.max_iterations
    if args.run_name is not None:
        cfg.train.run_name = args.run_name
    if args.logdir is not None:
        cfg.train.logdir = args.logdir
    if args.base is not None:
        cfg.daac.base_checkpoint = os.path.abspath(find_checkpoint(args.base))
    if cfg.train.actor.get("class_name", "").endswith("DAACActor") and not cfg.daac.base_checkpoint:
        raise ConfigError(f"task '{cfg.name}' trains DAAC on a frozen stage-1 policy: pass --base CHECKPOINT")
    if cfg.train.max_iterations < 1:
        raise ConfigError(f"--max-iterations must be at least 1, got {cfg.train.max_iterations}")
    if cfg.env.num_envs < 1:
        raise ConfigError(f"--num-envs must be at least 1, got {cfg.env.num_envs}")
    if args.max_minutes is not None and args.max_minutes <= 0:
        raise ConfigError(f"--max-minutes must be positive, got {args.max_minutes}")
    return cfg, ckpt, run_dir


def _new_run_dir(cfg) -> str:
    stamp = datetime.datetime.now().strftime("%Y-%m-%d_%H-%M-%S")
    name = f"{stamp}_{cfg.train.run_name}" if cfg.train.run_name else stamp
    return os.path.join(cfg.train.logdir, cfg.train.experiment_name, name)


def train(args: argparse.Namespace):
    """Run training as the CLI does; returns the summary and the runner."""
    from hfplp_newton.device import resolve_device
    from hfplp_newton.rl.reparam import PD_FRACTION_MODEL
    from hfplp_newton.rl.runner import find_checkpoint, load_checkpoint, validate_train_config

    cfg, resume_ckpt, run_dir = _resolve_config(args)
    validate_train_config(cfg)  # before the slow env build
    rank, world = int(os.getenv("RANK", "0")), int(os.getenv("WORLD_SIZE", "1"))
    device = resolve_device(args.device)
    if world > 1:
        # torchrun: one process per GPU, each with its own model and envs (--num-envs is per process)
        if device.startswith("cuda"):
            device = f"cuda:{int(os.getenv('LOCAL_RANK', '0'))}"
        cfg.env.seed += rank
    fine_tune = None
    if cfg.train.actor.get("class_name") == PD_FRACTION_MODEL and not (args.fine_tune or resume_ckpt):
        raise ConfigError(f"train.actor.class_name={PD_FRACTION_MODEL!r} re-expresses a trained HFPLP policy: pass "
                          "--fine-tune CHECKPOINT (from scratch its skip would stay zero)")
    if cfg.train.speed_feedback_gain and not (args.fine_tune or resume_ckpt):
        raise ConfigError(f"train.speed_feedback_gain={cfg.train.speed_feedback_gain:g} closes a loop around a trained "
                          "policy: pass --fine-tune CHECKPOINT (from scratch there is no policy to close it around)")
    if args.fine_tune:
        fine_tune_path = find_checkpoint(args.fine_tune)
        fine_tune = load_checkpoint(fine_tune_path, "cpu")
        cfg.train.fine_tuned_from = os.path.abspath(fine_tune_path)
        if "critic_state_dict" not in fine_tune and cfg.train.critic_warmup_iterations < 1:
            raise ConfigError(
                f"--fine-tune {args.fine_tune}: {fine_tune_path} has no critic (an actor-only slim checkpoint); "
                "set train.critic_warmup_iterations (e.g. 50) to fit a fresh critic before the actor learns"
            )
        if os.path.isfile(os.path.join(os.path.dirname(fine_tune_path), "config.json")):
            from hfplp_newton.rl.policy import load_run_config
            from hfplp_newton.rl.reparam import adapt_for_fine_tune
            from hfplp_newton.tasks import check_base_compatible

            trained_cfg = load_run_config(fine_tune_path)[0]
            # the same policy re-expressed for what this fine-tune changes (tau_ff scale, history, critic input)
            fine_tune, changes = adapt_for_fine_tune(trained_cfg, cfg, fine_tune, f"--fine-tune {args.fine_tune}")
            for change in changes:
                print(f"[hfplp-train] {fine_tune_path}: {change}", flush=True)
            check_base_compatible(cfg, trained_cfg, source=f"--fine-tune {args.fine_tune}", fine_tune=True)
        elif cfg.train.speed_feedback_gain:
            raise ConfigError(f"--fine-tune {args.fine_tune}: no config.json beside {fine_tune_path}, so whether its "
                              "weights carry a speed loop is unknown; train.speed_feedback_gain needs the run's config")
    run_dir = run_dir or _new_run_dir(cfg)

    from hfplp_newton.io import atomic_write_json
    from hfplp_newton.rl.runner import hold_actor, make_runner, seed_rngs
    from hfplp_newton.tasks import make_env

    lead = rank == 0  # only the first process writes the run directory

    def save_config() -> None:
        saved = config_to_dict(cfg)
        if args.base is not None and not resume_ckpt:
            saved["daac"]["base_checkpoint"] = _copy_base(cfg.daac.base_checkpoint, run_dir)
        elif _inside(cfg.daac.base_checkpoint, run_dir):  # a resumed run's own base/ copy stays relative
            saved["daac"]["base_checkpoint"] = os.path.relpath(cfg.daac.base_checkpoint, run_dir)
        atomic_write_json(os.path.join(run_dir, "config.json"), saved)

    if lead:
        os.makedirs(run_dir, exist_ok=True)
        if not resume_ckpt:  # a resumed run's config is rewritten once its checkpoint has loaded (below)
            save_config()
    where = f" (rank {rank} of {world})" if world > 1 else ""
    print(f"[hfplp-train] task {cfg.name} | {cfg.env.num_envs} envs on {device}{where} | run {run_dir}", flush=True)
    t0 = time.monotonic()
    env = make_env(cfg, device)
    total = cfg.train.max_iterations
    seed_rngs(cfg.env.seed)  # the same --seed gives the same run
    runner = make_runner(cfg, env, device, log_dir=run_dir if lead else None, tensorboard=not args.no_tensorboard)
    if resume_ckpt:
        runner.load(resume_ckpt, map_location=device)  # also the curricula's progress
        if lead:  # only now: a resume its checkpoint refuses leaves the run's config as it was
            save_config()
        runner.current_learning_iteration += 1  # the saved iteration is complete
        # a resumed segment draws its own noise, not a replay of the run's first iterations
        seed_rngs(cfg.env.seed + runner.current_learning_iteration)
        print(f"[hfplp-train] resumed from {resume_ckpt} at iteration {runner.current_learning_iteration}", flush=True)
        # for one episode length the finished episodes are tails of ones cut by the resume: mark those rows
        warmup = math.ceil(runner.env.max_episode_length / cfg.train.num_steps_per_env)
        runner.cfg["logger"]["partial_episodes_until"] = runner.current_learning_iteration + warmup
    else:
        env.start_curricula()  # a fresh run starts the force curriculum and the reward ramps (if any) at zero
    if fine_tune is not None:
        has_critic = "critic_state_dict" in fine_tune
        runner.alg.load(fine_tune, {"actor": True, "critic": has_critic}, strict=True)
        print(f"[hfplp-train] fine-tuning from {args.fine_tune}" + ("" if has_critic else ", with a fresh critic"),
              flush=True)
    # a fine-tune's critic warm-up counts from the run's start: a resume holds only what is left of it
    hold_actor(runner.alg, cfg.train.critic_warmup_iterations - runner.current_learning_iteration)
    print(f"[hfplp-train] environment ready in {time.monotonic() - t0:.1f} s", flush=True)

    start = runner.current_learning_iteration
    deadline = None if args.max_minutes is None else time.monotonic() + 60.0 * args.max_minutes
    chunk = max(cfg.train.save_interval, 1)
    seconds_per_it = None  # of the last chunk: how many iterations fit before the deadline
    t_learn = time.monotonic()
    finished = _count_updates(runner, start - 1)

    def save_finished() -> int:
        """Checkpoint the last finished iteration (its weights are the runner's now); returns its number."""
        done = finished[0]
        if lead and done >= start:
            now = runner.current_learning_iteration
            runner.current_learning_iteration = done
            runner.save(os.path.join(run_dir, f"model_{done}.pt"))
            runner.current_learning_iteration = now
        return done

    # dropped contacts are counted and training goes on, from a checkpoint written first
    getattr(env, "env", env).sim.on_first_contact_overflow = save_finished
    try:
        with _sigterm_as_interrupt():
            while runner.current_learning_iteration < total:
                # end each chunk on a multiple of save_interval, where rsl-rl's periodic save and its
                # end-of-learn save write the same file (other ends left a second checkpoint per chunk)
                current = runner.current_learning_iteration
                todo = chunk_iterations(current, chunk, total, None if deadline is None else deadline - time.monotonic(),
                                        seconds_per_it)
                t_chunk = time.monotonic()
                quiet = contextlib.nullcontext() if args.verbose else contextlib.redirect_stdout(io.StringIO())
                with quiet:
                    # spread the episodes' ends on a resume too: the env starts every episode at once, and for an
                    # episode's length only falls could finish, which the logged fall rate and reward showed as a dip
                    runner.learn(todo, init_at_random_ep_len=current == start)
                runner.current_learning_iteration += 1
                seconds_per_it = (time.monotonic() - t_chunk) / todo
                if deadline is not None and time.monotonic() > deadline:
                    print(f"[hfplp-train] --max-minutes reached; resume with --resume {run_dir}", flush=True)
                    break
    except KeyboardInterrupt:
        # Ctrl-C, SIGTERM (`timeout`, a machine's shutdown) or SIGINT keep the work since the last periodic checkpoint: the weights
        # are those of the last finished update, saved under that iteration's number.
        done = save_finished()
        if lead and done >= start:
            runner.current_learning_iteration = done + 1
        print(f"[hfplp-train] interrupted after iteration {done}; resume with --resume {run_dir}", flush=True)
    learn_time = time.monotonic() - t_learn
    if world > 1:
        print(f"[hfplp-train] rank {rank}: policy checksum {_checksum(runner):.9e}", flush=True)
    if not lead:
        return {"run_dir": run_dir, "rank": rank}, runner
    return _summary(runner, run_dir, start, learn_time), runner


@contextlib.contextmanager
def _sigterm_as_interrupt():
    """Turn SIGTERM into the KeyboardInterrupt that Ctrl-C raises, so both end with a checkpoint."""
    import signal
    import threading

    if threading.current_thread() is not threading.main_thread():
        yield  # signal handlers can only be set from the main thread
        return

    def interrupt(signum, frame):
        raise KeyboardInterrupt(f"signal {signum}")

    previous = signal.signal(signal.SIGTERM, interrupt)
    try:
        yield
    finally:
        signal.signal(signal.SIGTERM, previous)


def chunk_iterations(current: int, chunk: int, total: int, seconds_left: float | None = None,
                     seconds_per_it: float | None = None) -> int:
    """Iterations of the next ``runner.learn`` call from iteration ``current``: up to the next multiple of ``chunk``
    (the save interval, where rsl-rl's periodic save and its end-of-learn save write the same file) and at most to
    ``total``; with ``seconds_left`` to a ``--max-minutes`` deadline and the last chunk's ``seconds_per_it``, no more
    than fit before the deadline (at least one), so that a run ends at its deadline, not up to a chunk after it."""
    todo = min((current // chunk + 1) * chunk - current + 1, total - current)
    if seconds_left is not None and seconds_per_it is not None and seconds_per_it > 0:
        todo = max(1, min(todo, int(seconds_left / seconds_per_it)))
    return todo


def _count_updates(runner, last: int) -> list[int]:
    """Count PPO updates from iteration ``last``: element 0 of the returned list is the last finished iteration.

    The runner's own counter cannot tell an interrupted first iteration of ``learn`` from a finished one.
    """
    finished, update = [last], runner.alg.update

    def counted_update(*args, **kwargs):
        out = update(*args, **kwargs)
        finished[0] += 1
        return out

    runner.alg.update = counted_update
    return finished


def _inside(path: str, folder: str) -> bool:
    """Whether ``path`` (non-empty) lies inside ``folder``."""
    if not path:
        return False
    path, folder = os.path.abspath(path), os.path.abspath(folder)
    return os.path.commonpath([path, folder]) == folder and path != folder


def _copy_base(base_ckpt: str, run_dir: str) -> str:
    """Store the frozen base policy (actor only) and its config in ``run_dir/base``, so the run is self-contained.

    Returns the copy's path relative to ``run_dir``, as the saved config names it.
    """
    import shutil

    from hfplp_newton.rl.runner import slim_checkpoint

    base_dir = os.path.join(run_dir, "base")
    os.makedirs(base_dir, exist_ok=True)
    shutil.copyfile(os.path.join(os.path.dirname(base_ckpt), "config.json"), os.path.join(base_dir, "config.json"))
    slim_checkpoint(base_ckpt, os.path.join(base_dir, os.path.basename(base_ckpt)), keep_critic=False)
    return os.path.join("base", os.path.basename(base_ckpt))


def _checksum(runner) -> float:
    """A number that differs between processes if their policies (with CENet or DO) went out of sync."""
    import torch

    with torch.no_grad():
        return float(sum((p.double() * (i + 1)).sum() for i, p in enumerate(runner.alg.get_policy().parameters())))


def _summary(runner, run_dir: str, start: int, learn_time: float) -> dict:
    from hfplp_newton.rl.logging import read_progress
    from hfplp_newton.rl.runner import find_checkpoint

    rows = read_progress(os.path.join(run_dir, "progress.csv"))
    last = rows[-1] if rows else {}
    done = runner.current_learning_iteration - start
    steps = done * runner.cfg["num_steps_per_env"] * runner.env.num_envs
    summary = {
        "run_dir": run_dir,
        "checkpoint": find_checkpoint(run_dir),
        "iterations": runner.current_learning_iteration,
        "iterations_this_call": done,
        "env_steps_this_call": steps,
        "learn_time_s": learn_time,
        "steps_per_s": steps / learn_time if learn_time > 0 else float("nan"),
    }
    for key in ("mean_reward", "mean_episode_length", "vel_tracking_error", "fall_rate", "terrain_level"):
        value = last.get(key, float("nan"))
        summary[key] = value
    # where this call's iterations went: rsl-rl's rollout (env steps + policy) against the PPO update
    this_call = [r for r in rows if r.get("iteration", -1) >= start]

    def mean_of(key: str) -> float:
        values = [r[key] for r in this_call if math.isfinite(r.get(key, float("nan")))]
        return sum(values) / len(values) if values else float("nan")

    summary["collection_s_per_it"] = mean_of("collection_time_s")
    summary["learning_s_per_it"] = mean_of("learning_time_s")
    total = summary["collection_s_per_it"] + summary["learning_s_per_it"]
    summary["collection_share"] = summary["collection_s_per_it"] / total if total > 0 else float("nan")
    return summary


def _print_summary(s: dict) -> None:
    def fmt(v):
        return "n/a" if isinstance(v, float) and math.isnan(v) else (f"{v:.3f}" if isinstance(v, float) else str(v))

    print("\n[hfplp-train] summary")
    for key, value in s.items():
        print(f"  {key:>22}: {fmt(value)}")


def main(argv: list[str] | None = None) -> int:
    args = parse_args(argv)
    try:
        summary, _ = train(args)
    except (ConfigError, FileNotFoundError, ValueError) as err:
        print(f"hfplp-train: error: {err}", file=sys.stderr)
        return 2
    if "rank" not in summary:
        _print_summary(summary)
    return 0


if __name__ == "__main__":
    sys.exit(main())
