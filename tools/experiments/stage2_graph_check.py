"""Stage 2 inside the env-step graph (issue 19 item 3), on a CUDA device.

1. Correctness: with ``env.sim.capture_env_step`` the base action after every replayed step equals the
   frozen base policy applied to that step's observation (the forward pass is recorded in the graph).
2. Speed: env-steps/s of the captured env step for stage 1 (the base's own task) and for stage 2
   (``hfplp_daac`` on that base) at the same env count, terrain and forces; the ratio is the target
   of ">= 90 % of stage 1".

Usage (a stage-1 run directory or checkpoint as the base):
    python tools/experiments/stage2_graph_check.py --base RUN --num-envs 4096 --json out.json
"""

from __future__ import annotations

import argparse
import json

import torch
import warp as wp


def _env_steps_per_s(env, steps: int, num_actions: int) -> float:
    from hfplp_newton.tools.bench import timed

    gen = torch.Generator(device=env.device).manual_seed(0)

    def step():
        env.step(0.3 * torch.randn(env.num_envs, num_actions, generator=gen, device=env.device))

    for _ in range(30):  # past the eager warm-up steps: the graph is recorded and replayed
        step()
    return env.num_envs * steps / timed(step, steps, lambda: wp.synchronize_device(str(env.sim.device)))


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--base", required=True, help="stage-1 run directory or checkpoint")
    p.add_argument("--task", default="hfplp_daac")
    p.add_argument("--num-envs", type=int, default=4096)
    p.add_argument("--steps", type=int, default=200)
    p.add_argument("--terrain", default="heightfield", choices=["plane", "heightfield"])
    p.add_argument("--json", default=None)
    p.add_argument("--device", default="cuda:0", help="cpu: a smoke run of this script, eager (nothing is recorded)")
    p.add_argument("--set", dest="overrides", action="append", default=[], metavar="KEY=VALUE",
                   help="a config override for both stages, e.g. the base's env.actuator.feedforward_offset")
    args = p.parse_args()

    from hfplp_newton.config import load_task
    from hfplp_newton.rl.policy import load_run_config
    from hfplp_newton.tasks import make_env

    device = args.device
    graphed = device.startswith("cuda")
    sets = [f"env.terrain.kind={args.terrain}", f"env.sim.capture_env_step={str(graphed).lower()}", "env.disturbance.enabled=true",
            *args.overrides]
    cfg = load_task(args.task, sets)
    cfg.env.num_envs = args.num_envs
    cfg.daac.base_checkpoint = args.base
    comp = make_env(cfg, device)

    # 1. the recorded base forward pass agrees with an eager one on every replayed step
    worst = 0.0
    zeros = torch.zeros(args.num_envs, 12, device=device)
    for i in range(40):
        obs, *_ = comp.step(zeros)
        if comp.env._step_graph is not None or not graphed:
            with torch.inference_mode():
                eager = comp._base_action_of(comp.env.obs)
            worst = max(worst, float((obs["base_action"] - eager).abs().max()))
    replayed = comp.env._step_graph is not None or not graphed
    stage2 = _env_steps_per_s(comp, args.steps, 12)
    del comp
    if graphed:
        torch.cuda.empty_cache()

    base_cfg, _ = load_run_config(args.base, sets, device)
    base_cfg.env.num_envs = args.num_envs
    base_cfg.daac.base_checkpoint = ""
    base_env = make_env(base_cfg, device)
    stage1 = _env_steps_per_s(base_env, args.steps, base_env.num_actions)
    result = {
        "device_name": torch.cuda.get_device_name(0) if graphed else device, "num_envs": args.num_envs, "terrain": args.terrain,
        "graph_replayed": replayed, "max_abs_base_action_diff": worst,
        "stage1_env_steps_per_s": round(stage1), "stage2_env_steps_per_s": round(stage2),
        "ratio": round(stage2 / stage1, 3),
    }
    print(json.dumps(result), flush=True)
    if args.json:
        with open(args.json, "w") as f:
            json.dump(result, f, indent=1)
    if not replayed or worst > 1e-4:
        raise SystemExit(f"stage-2 graph check failed: replayed={replayed}, max |diff| = {worst}")


if __name__ == "__main__":
    main()
