"""Does a DreamWaQ policy act on its velocity estimate? Walk it on flat ground at v_x = 1 m/s and fixed joint
dampings (nominal otherwise) with the velocity part of CENet's code replaced: by the true base velocity (an oracle
estimator), by CENet's estimate plus an offset on v_x, or by a constant v_x. If the speed it walks follows the
velocity it is fed (slower when told it is fast), the policy closes the loop on its estimate and a better estimator
would flatten its speed curve over the damping; if not, the policy has learned to ignore the estimate.

Feeds: ``cenet`` (as trained), ``true`` (the true base velocity), ``offset:D`` (CENet's v_x + D m/s) and
``const:V`` (v_x = V m/s); v_y and v_z stay CENet's except for ``true`` and the odometry feeds. The latent z is always
CENet's. The odometry feeds are the kinematic estimator a robot can run (``hfplp_newton.mdp.odometry``, the input
of ``train.actor.velocity_input=odometry``): the legs' odometry at each foot's contact point averaged over the feet in
contact (the sim's vertical foot force > 1 N, as a Go2's foot force sensors tell it), exact (``odometry``) or with
the sensor noise of the frame the actor reads (``odometry_noisy``, the env's ``odometry`` observation);
``odometry:T`` and ``odometry_noisy:T`` low-pass it with time constant T [s].

Usage: python tools/experiments/velocity_feed.py [--envs 32] [--seconds 8] [--damping 0,2,4]
           [--feeds cenet,true,offset:-0.3,offset:0.3] OUT_CSV NAME=RUN [NAME=RUN ...]
       python tools/experiments/velocity_feed.py --from-csv OUT_CSV
Writes one row per (policy, feed, damping) to OUT_CSV and prints a Markdown table of the speeds.
"""

from __future__ import annotations

import argparse
import math
import os
import sys

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from estimator_capacity import FLAT_COMMAND, collect  # noqa: E402
from estimator_check import SETTLE_S, add_flat_walk_arguments, check_flat_walk_arguments, policy_steps  # noqa: E402
from push_margin import parse_run_arguments, run_each  # noqa: E402

__all__ = ["ODOMETRY_FEEDS", "StanceOdometry", "feed_function", "feed_rows", "main", "parse_feeds", "table"]


def parse_feeds(text: str) -> list[str]:
    """``"cenet,true,offset:0.3"`` -> the feed names; raises ValueError naming the bad item."""
    feeds = [t.strip() for t in text.split(",")]
    for item in feeds:
        feed_function(item)
    return list(dict.fromkeys(feeds))


ODOMETRY_FEEDS = ("odometry", "odometry_noisy")
"""The kinematic feeds (``StanceOdometry``)."""


def feed_function(name: str):
    """The feed ``name`` as ``(estimate, env, obs) -> fed velocity`` ((envs, 3) [m/s]; ``collect``'s ``feed``); None
    for ``cenet``. A fresh one per walk: the low-passed feeds keep state.

    Raises ValueError naming ``name`` if it is none of the module docstring's feeds."""
    if name == "cenet":
        return None
    if name == "true":
        return lambda estimate, env, obs: env.base_lin_vel.clone()
    kind, colon, value = name.partition(":")
    try:
        number = float(value) if colon or kind not in ODOMETRY_FEEDS else 0.0
    except ValueError:
        number = math.nan
    if kind in ODOMETRY_FEEDS and math.isfinite(number) and number >= 0.0:
        return StanceOdometry(kind == "odometry_noisy", number)
    if kind not in ("offset", "const") or not math.isfinite(number):
        raise ValueError(f"--feeds takes cenet, true, offset:D, const:V (D, V in m/s), odometry[:T] or "
                         f"odometry_noisy[:T] (T >= 0 s), got {name!r}")

    def fed(estimate, env, obs):
        out = estimate.clone()
        out[:, 0] = out[:, 0] + number if kind == "offset" else number
        return out

    return fed


class StanceOdometry:
    """The odometry feeds: the stance legs' odometry of the env, exact or as the actor's frame reads it (``noisy``),
    low-passed with time constant ``time_constant`` [s] (0: none)."""

    def __init__(self, noisy: bool, time_constant: float):
        self.noisy, self.time_constant = noisy, time_constant
        self.value = None

    def __call__(self, estimate, env, obs):
        from hfplp_newton.mdp.odometry import stance_average

        if self.noisy:
            raw = obs["odometry"].clone()
        else:
            legs = env.leg_odometry.leg_velocities(env.sim.body_q, env.foot_pos, env.joint_vel, env.base_ang_vel)
            raw = stance_average(legs, env.foot_contact)
        blend = 1.0 if self.time_constant == 0.0 or self.value is None else env.dt / (self.time_constant + env.dt)
        self.value = raw if self.value is None else self.value + blend * (raw - self.value)
        return self.value.to(estimate.device, estimate.dtype)


def feed_rows(name: str, run: str, feeds: list[str], dampings: list[float], envs: int, seconds: float) -> list[dict]:
    """One row per (feed, damping): the mean true v_x the policy walks, the v_x it was fed, CENet's own v_x and the
    rms error of the fed v_x [m/s], over every env and the steps after ``SETTLE_S``."""
    from hfplp_newton.evaluation.rollout import nominal_overrides

    settle, steps = policy_steps(run, seconds)
    rows = []
    for feed in feeds:
        for d in dampings:
            fn = feed_function(feed)  # a fresh one per walk: the low-passed feeds keep state
            data = collect(run, [*nominal_overrides(envs, 0), f"env.domain_rand.joint_damping=[{d},{d}]"], steps,
                           command=FLAT_COMMAND, cenet=True, feed=fn)
            true, cenet = data["velocity"][settle:, :, 0], data["cenet"][settle:, :, 0]
            fed = data["fed"][settle:, :, 0] if fn else cenet
            rows.append({"policy": name, "feed": feed, "damping": d, "speed_mps": float(true.mean()),
                         "fed_vx_mps": float(fed.mean()), "cenet_vx_mps": float(cenet.mean()),
                         "fed_rms_error_mps": float(((fed - true) ** 2).mean() ** 0.5)})
            print(f"{name} feed {feed:12s} damping {d:g}: speed {rows[-1]['speed_mps']:.3f} m/s, fed v_x "
                  f"{rows[-1]['fed_vx_mps']:.3f} (rms error {rows[-1]['fed_rms_error_mps']:.3f}), CENet v_x "
                  f"{rows[-1]['cenet_vx_mps']:.3f}", flush=True)
    return rows


def table(rows: list[dict]) -> str:
    """Markdown: per (policy, feed) the speed at each damping [m/s] (and the v_x fed). ``rows``: ``feed_rows``'s, or
    the same read back from the CSV (strings)."""
    rows = [{**r, **{k: float(r[k]) for k in ("damping", "speed_mps", "fed_vx_mps")}} for r in rows]
    dampings = sorted({r["damping"] for r in rows})
    head = " / ".join(f"{d:g}" for d in dampings)
    lines = [f"| policy | feed | speed at damping {head} [m/s] | v_x fed [m/s] |", "| --- | --- | --- | --- |"]
    for key in dict.fromkeys((r["policy"], r["feed"]) for r in rows):
        by_d = {r["damping"]: r for r in rows if (r["policy"], r["feed"]) == key}
        speeds = " / ".join(f"{by_d[d]['speed_mps']:.2f}" if d in by_d else "-" for d in dampings)
        fed = " / ".join(f"{by_d[d]['fed_vx_mps']:.2f}" if d in by_d else "-" for d in dampings)
        lines.append(f"| {key[0]} | {key[1]} | {speeds} | {fed} |")
    return "\n".join(lines)


def main(argv: list[str]) -> int:
    p = argparse.ArgumentParser(prog="velocity_feed.py", description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    add_flat_walk_arguments(p, envs=32)
    p.add_argument("--feeds", default="cenet,true,offset:-0.3,offset:0.3", help="velocity feeds (default: %(default)s)")
    args, code = parse_run_arguments(p, argv, table)
    if args is None:
        return code
    dampings = check_flat_walk_arguments(p, args)
    try:
        feeds = parse_feeds(args.feeds)
    except ValueError as err:
        p.error(str(err))
    return run_each("velocity_feed.py", args, lambda tmp: None,
                    lambda name, run, _, tmp: feed_rows(name, run, feeds, dampings, args.envs, args.seconds), table)


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
