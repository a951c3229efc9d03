"""The benchmark's raw-physics floor: timed from the env's state, which it puts back."""

import torch
import warp as wp

from hfplp_newton.tools.bench import bench_one, timed_from_state

from .conftest import make_env


def test_raw_physics_is_timed_from_the_env_state_and_leaves_it_as_found():
    env = make_env(2, overrides=["env.terrain.kind=plane"])
    sim = env.sim
    arrays = [sim.state.joint_q, sim.state.joint_qd, sim.state.body_q, sim.state.body_qd]
    before = [wp.to_torch(a).clone() for a in arrays]
    heights = []

    def substeps():
        sim.step()
        heights.append(float(sim.joint_q[0, 2]))

    seconds = timed_from_state(arrays, substeps, steps=5, sync=lambda: None, every=2)
    assert seconds > 0.0 and len(heights) == 5
    # chunks of 2 start from the same state: steps 1, 3 and 5 see the same first substeps
    assert heights[0] == heights[2] == heights[4] and heights[1] == heights[3]
    assert heights[1] != heights[0]  # the base moves (it settles from its spawn height)
    for a, b in zip(arrays, before, strict=True):
        torch.testing.assert_close(wp.to_torch(a), b, rtol=0, atol=0)


def test_bench_rows_per_capture_setting():
    rows = bench_one(2, "plane", ["off", "on"], steps=3, device="cpu", contacts="mujoco", task="hfplp")
    assert [r["capture"] for r in rows] == ["off", "on"]
    for r in rows:
        assert r["env_steps_per_s"] > 0 and r["physics_steps_per_s"] > 0
        env, physics = r["env_steps_per_s"], r["physics_steps_per_s"]
        rounding = 0.5 / physics + 0.5 * env / physics**2 + 0.0005  # both rates are rounded to integers
        assert abs(r["ratio"] - env / physics) <= rounding
