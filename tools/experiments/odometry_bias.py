"""How far the stance odometry a policy reads (``obs["odometry"]``, what a speed loop closes through) is from the
true base velocity (``obs["estimator"]``) during the walk test: flat ground, the nominal robot, ``--command``
(default v_x = 1 m/s), after hfplp-play's ``--settle`` (default the first second; ``--settle 0 --seconds 0.4``: the
start from standstill alone); ``--set`` changes the env (e.g. the joint damping). Prints the mean true and odometry
v_x, the bias and the per-frame rms error [m/s] (docs/training.md, 2026-12-25 06:30 and 08:55).

Usage: python tools/experiments/odometry_bias.py RUN [hfplp-play's options: --num-envs 16 --seconds 10 --settle 1 --set ...]
"""

from __future__ import annotations

import sys

import torch
from tensordict import TensorDict

from hfplp_newton.rl.policy import load_policy
from hfplp_newton.tools.play import flat_walk_env, parse_args  # the walk test's env


def odometry_bias(argv: list[str]) -> dict[str, float]:
    """``{"true_vx", "odometry_vx", "bias", "rms"}`` [m/s] of the walk test of ``argv`` (hfplp-play's arguments)."""
    args = parse_args(argv)
    cfg, ckpt, env, device = flat_walk_env(args)
    policy, _ = load_policy(cfg, ckpt, env, device)
    obs, settle = env.get_observations(), int(round(args.settle / env.dt))
    odometry, true = [], []
    with torch.inference_mode():
        for k in range(int(round(args.seconds / env.dt))):
            obs, _, _, _ = env.step(policy(TensorDict(dict(obs), batch_size=[env.num_envs])))
            if k >= settle:
                odometry.append(obs["odometry"][:, 0].clone())
                true.append(obs["estimator"][:, 0].clone())
    o, t = torch.stack(odometry), torch.stack(true)
    return {"true_vx": t.mean().item(), "odometry_vx": o.mean().item(), "bias": (o - t).mean().item(),
            "rms": ((o - t) ** 2).mean().sqrt().item()}


if __name__ == "__main__":
    if len(sys.argv) < 2 or sys.argv[1].startswith("-"):
        sys.exit(__doc__.strip().splitlines()[-1])
    r = odometry_bias(sys.argv[1:])
    print(f"{sys.argv[1]}: true v_x {r['true_vx']:.3f}, odometry v_x {r['odometry_vx']:.3f}, "
          f"bias {r['bias']:+.3f} m/s, rms {r['rms']:.3f}")
