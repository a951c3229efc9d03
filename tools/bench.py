"""Benchmark env-steps/s of the full env step against the raw Newton physics step of the same model.

"Raw physics" replays only the solver's substeps (no actuator, disturbance, sensors, terms or
resets) from the state the env steps left, put back every few steps: without resets the robots
would fall and pile up contacts, a slower floor than the physics inside the env step. The ratio
full / raw is the share of the policy step's time spent in physics. Graph
settings: "off" (eager), "on" (the substeps as a Warp graph), "env" (the whole env step as one
CUDA graph, ``env.sim.capture_env_step``; CUDA only).

Examples:
    hfplp-bench --num-envs 4096 8192 16384 --terrain plane heightfield
    hfplp-bench --num-envs 16384 --terrain plane --capture env on
    hfplp-bench --device cpu --num-envs 16 --steps 50
"""

from __future__ import annotations

import argparse
import sys
import time

__all__ = ["bench_one", "main", "timed", "timed_from_state"]

RESTORE_EVERY = 10
"""Raw-physics steps between restores of the starting state."""


def timed(fn, steps: int, sync) -> float:
    """Seconds for ``steps`` calls of ``fn``, ``sync()`` before and after (the device's queue drained)."""
    sync()
    t0 = time.perf_counter()
    for _ in range(steps):
        fn()
    sync()
    return time.perf_counter() - t0


def timed_from_state(arrays, fn, steps: int, sync, every: int = RESTORE_EVERY) -> float:
    """Seconds for ``steps`` calls of ``fn``, timed in chunks of ``every``; the Warp ``arrays`` (the
    state ``fn`` advances) are put back to their values at the call before each chunk (untimed) and
    at the end."""
    import warp as wp

    saved = [wp.clone(a) for a in arrays]

    def restore():
        for dst, src in zip(arrays, saved, strict=True):
            wp.copy(dst, src)

    total, done = 0.0, 0
    while done < steps:
        restore()
        chunk = min(every, steps - done)
        total += timed(fn, chunk, sync)
        done += chunk
    restore()
    sync()
    return total


def bench_one(num_envs: int, terrain: str, captures: list[str], steps: int, device: str, contacts: str, task: str):
    """Time ``steps`` policy steps of the full env and of the raw physics, per capture setting
    ("off", "on" or "env"). One env is built per call; its graphs are switched per setting.
    """
    import torch
    import warp as wp

    from hfplp_newton.config import load_task
    from hfplp_newton.env import LocomotionEnv

    cfg = load_task(task, [f"env.terrain.kind={terrain}"])
    cfg.env.num_envs = num_envs
    cfg.env.disturbance.enabled = True
    cfg.env.sim.capture_graph = any(c != "off" for c in captures)
    cfg.env.sim.use_mujoco_contacts = contacts == "mujoco"
    t0 = time.perf_counter()
    env = LocomotionEnv(cfg.env, device)
    build_s = time.perf_counter() - t0
    sim = env.sim
    graph = sim._graph
    sync = wp.synchronize_device if device != "cpu" else (lambda: None)
    gen = torch.Generator(device=env.device).manual_seed(0)

    def env_step():
        env.step(0.5 * torch.randn(num_envs, env.num_actions, generator=gen, device=env.device))

    def raw_substeps():
        # Only the solver's substeps on the same model and state: the physics floor of a policy step.
        for _ in range(sim.decimation):
            if not cfg.env.sim.use_mujoco_contacts:
                sim.collision_pipeline.collide(sim.state, sim.contacts)
            sim.solver.step(sim.state, sim._next_state, sim.control, sim.contacts, sim.substep_dt)
            sim.state, sim._next_state = sim._next_state, sim.state

    raw_substeps()
    raw_graph = None
    if graph is not None:
        with wp.ScopedCapture(device=device) as cap:
            raw_substeps()
        raw_graph = cap.graph

    results = []
    for capture in captures:
        sim._graph = graph if capture != "off" else None
        env.cfg.sim.capture_env_step = capture == "env"
        env._step_graph = None  # the eager steps of the other settings would keep its buffers up to date
        for _ in range(10):  # warm-up: compile, allocate, first resets
            env_step()
        env_s = timed(env_step, steps, sync)
        raw = (lambda: wp.capture_launch(raw_graph)) if capture != "off" else raw_substeps
        state = sim.state
        raw_s = timed_from_state([state.joint_q, state.joint_qd, state.body_q, state.body_qd], raw, steps, sync)
        full, physics = num_envs * steps / env_s, num_envs * steps / raw_s
        results.append(
            {
                "num_envs": num_envs,
                "terrain": terrain,
                "contacts": contacts,
                "capture": capture,
                "build_s": round(build_s, 1),
                "env_steps_per_s": round(full),
                "physics_steps_per_s": round(physics),
                "ratio": round(full / physics, 3),
            }
        )
    return results


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(prog="hfplp-bench", description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--num-envs", type=int, nargs="+", default=[4096, 8192, 16384])
    p.add_argument("--terrain", nargs="+", default=["plane", "heightfield"], choices=["plane", "heightfield"])
    p.add_argument("--capture", nargs="+", default=["on", "off"], choices=["on", "off", "env"])
    p.add_argument("--contacts", default="mujoco", choices=["mujoco", "newton"])
    p.add_argument("--steps", type=int, default=200, help="timed policy steps per case")
    p.add_argument("--device", default="auto")
    p.add_argument("--task", default="hfplp")
    p.add_argument("--json", default=None, help="also write the results to this JSON file")
    args = p.parse_args(argv)
    if args.steps < 1 or any(n < 1 for n in args.num_envs):
        print("hfplp-bench: error: --steps and --num-envs must be positive", file=sys.stderr)
        return 2
    from hfplp_newton.config import ConfigError
    from hfplp_newton.device import resolve_device
    from hfplp_newton.io import atomic_write_json

    try:
        device = resolve_device(args.device)
    except ConfigError as err:
        print(f"hfplp-bench: error: {err}", file=sys.stderr)
        return 2
    if "env" in args.capture and not device.startswith("cuda"):
        print(f"hfplp-bench: error: --capture env records a CUDA graph and needs a CUDA device, got {device!r}", file=sys.stderr)
        return 2
    import warp as wp

    name = wp.get_device(device).name
    print(f"# hfplp-bench on {device} ({name}), {args.steps} policy steps per case, {args.contacts} contacts")
    print(f"{'envs':>6} {'terrain':>11} {'graph':>5} {'build s':>8} {'env steps/s':>12} {'physics steps/s':>16} {'ratio':>6}")
    results = []
    for terrain in args.terrain:
        for n in args.num_envs:
            for r in bench_one(n, terrain, args.capture, args.steps, device, args.contacts, args.task):
                results.append(r)
                graph = r["capture"]
                print(
                    f"{n:>6} {terrain:>11} {graph:>5} {r['build_s']:>8.1f} {r['env_steps_per_s']:>12,} "
                    f"{r['physics_steps_per_s']:>16,} {r['ratio']:>6.2f}",
                    flush=True,
                )
    if args.json:
        atomic_write_json(args.json, {"device": device, "device_name": name, "results": results})
    return 0


if __name__ == "__main__":
    sys.exit(main())
