"""What a restart does to the terrain curriculum: every env begins a fresh episode at once, with rsl-rl's random
episode offsets (``init_at_random_ep_len``), as at the start of every resumed training call.

A run's full checkpoint holds its envs' terrain levels; the first ``--num-envs`` of them start the env, and the
policy (its mean action) walks in the run's training conditions for ``--seconds`` (three episode lengths by
default), once per arm, from the same seed:

- ``skip``: the env's rule. The first episode after the restart is not judged; every later one is promoted past
  half a sub-terrain and demoted under half its command;
- ``previous``: the rule until 2026-12-21. Every episode is judged, one the random offset cut short on the time it
  ran for the demotion but on the full half sub-terrain for the promotion;
- ``share``: a candidate that was not kept. As ``previous``, with the promotion past the share of half a sub-terrain
  that the cut episode ran.

Prints and writes the mean terrain level and the promotions and demotions so far, every second, per arm. In training
the first episode after each resume cost 0.07-0.12 of a level under the ``previous`` rule (``docs/training.md``,
2026-12-21 22:36).

Usage: python tools/experiments/resume_dip.py CHECKPOINT OUT_CSV [--num-envs 256] [--seconds S] [--seed 1]
"""

from __future__ import annotations

import argparse
import os
import sys

import torch

from hfplp_newton.evaluation.common import pyplot, save_csv, save_figure
from hfplp_newton.evaluation.rollout import load_eval_policy

__all__ = ["ARMS", "level_trace", "main", "plot_levels"]

ARMS = ("skip", "previous", "share")


def level_trace(checkpoint: str, arm: str, num_envs: int, seconds: float | None, seed: int) -> list[dict]:
    """Rows (arm, time_s, mean_level, promoted, demoted) every second of a restart from ``checkpoint``'s levels."""
    if arm not in ARMS:
        raise ValueError(f"unknown arm {arm!r}; expected one of {', '.join(ARMS)}")
    state = torch.load(checkpoint, map_location="cpu", weights_only=False).get("infos", {}).get("env_state")
    if not state or "terrain" not in state:
        raise ValueError(f"{checkpoint}: no terrain levels (a full training checkpoint of a rough-terrain run has them)")
    levels = state["terrain"]["levels"]
    if num_envs > len(levels):
        raise ValueError(f"--num-envs {num_envs}: the checkpoint has the levels of {len(levels)} envs")
    torch.manual_seed(seed)
    ev = load_eval_policy(arm, checkpoint, "cpu", [f"env.num_envs={num_envs}", f"env.seed={seed}",
                                                    "env.sim.capture_env_step=false"])
    base = ev.base
    if base.curriculum is None or not base.curriculum.enabled:
        raise ValueError(f"{checkpoint}: its run has no terrain curriculum")
    # the env's own resume path, on the first num_envs envs' levels
    base.load_curriculum_state({**state, "terrain": {"levels": levels[:num_envs]}})
    update = base.curriculum.update
    full = ev.cfg.env.terminations.episode_length_s
    moves = {"up": 0, "down": 0}

    def counted(mask, distance, commanded):
        before = base.curriculum.levels.clone()
        if arm == "skip":
            update(mask, distance, commanded)
        else:  # every episode judged, a cut one on the time it ran (the env passes the full commanded distance)
            ran = torch.where(base.time_out_buf, base.episode_steps.float() * base.dt, full).clamp(max=full)
            up_share = ran / full if arm == "share" else torch.ones_like(ran)
            curriculum = base.curriculum
            half = curriculum.half_size
            curriculum.half_size = half * up_share
            try:
                update(mask, distance, commanded * ran / full)
            finally:
                curriculum.half_size = half
        moves["up"] += int((base.curriculum.levels > before).sum())
        moves["down"] += int((base.curriculum.levels < before).sum())

    base.curriculum.update = counted
    obs = ev.env.reset()
    if arm != "skip":
        base.episode_judged.fill_(True)  # the first episodes judged too, as before 2026-12-21
    gen = torch.Generator().manual_seed(seed)
    base.episode_length_buf.copy_(torch.randint(0, int(base.max_episode_length), (num_envs,), generator=gen))
    steps = int(round((seconds or 3 * base.max_episode_length * base.dt) / base.dt))
    per_second = max(int(round(1.0 / base.dt)), 1)
    rows = [{"arm": arm, "time_s": 0.0, "mean_level": float(base.curriculum.mean_level()), "promoted": 0, "demoted": 0}]
    with torch.inference_mode():
        for k in range(1, steps + 1):
            obs, *_ = ev.env.step(ev.act(obs))
            if k % per_second == 0:
                rows.append({"arm": arm, "time_s": round(k * base.dt, 3), "mean_level": float(base.curriculum.mean_level()),
                             "promoted": moves["up"], "demoted": moves["down"]})
    return rows


def plot_levels(rows: list[dict], path: str) -> str:
    """The mean terrain level against time since the restart, one line per arm; returns the PNG's path."""
    plt = pyplot()
    fig, ax = plt.subplots(figsize=(7, 4))
    for arm in dict.fromkeys(r["arm"] for r in rows):
        mine = [r for r in rows if r["arm"] == arm]
        ax.plot([r["time_s"] for r in mine], [r["mean_level"] for r in mine], label=arm)
    ax.set_xlabel("time since the restart [s]")
    ax.set_ylabel("mean terrain level")
    ax.legend(fontsize=8)
    return save_figure(fig, path)


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("checkpoint", help="a full training checkpoint (model_N.pt) of a rough-terrain run")
    p.add_argument("out_csv")
    p.add_argument("--num-envs", type=int, default=256)
    p.add_argument("--seconds", type=float, default=None, help="default: three episode lengths")
    p.add_argument("--seed", type=int, default=1)
    p.add_argument("--arms", default=",".join(ARMS), help=f"comma-separated, of {', '.join(ARMS)}")
    args = p.parse_args(argv)
    if args.num_envs < 1:
        p.error(f"--num-envs must be at least 1, got {args.num_envs}")
    rows = []
    try:
        for arm in args.arms.split(","):
            trace = level_trace(args.checkpoint, arm, args.num_envs, args.seconds, args.seed)
            rows += trace
            last = trace[-1]
            print(f"[resume-dip] {arm}: level {trace[0]['mean_level']:.3f} -> {last['mean_level']:.3f} after "
                  f"{last['time_s']:.0f} s ({last['promoted']} promoted, {last['demoted']} demoted)", flush=True)
    except (FileNotFoundError, ValueError) as err:
        print(f"resume_dip: error: {err}", file=sys.stderr)
        return 2
    save_csv(args.out_csv, rows)
    png = plot_levels(rows, os.path.splitext(args.out_csv)[0] + ".png")
    print(f"[resume-dip] wrote {args.out_csv} and {png}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
