"""A fall is the robot falling: terrain contact of a termination shape, the tilt limit, or a low base.

A prop pressing on the base is a disturbance, not a fall (issue: Table I counted the pendulum's
strike on the base as a fall).
"""

from __future__ import annotations

import math

import torch

from .conftest import make_env

BLOCK_USDA = """#usda 1.0
(
    defaultPrim = "block"
    kilogramsPerUnit = 1
    metersPerUnit = 1
    upAxis = "Z"
)

def Xform "block" (
    prepend apiSchemas = ["PhysicsRigidBodyAPI", "PhysicsMassAPI"]
)
{
    float physics:mass = 3
    double3 xformOp:translate = (0, 0, 0.52)
    uniform token[] xformOpOrder = ["xformOp:translate"]

    def Cube "box" (
        prepend apiSchemas = ["PhysicsCollisionAPI"]
    )
    {
        double size = 0.1
    }
}
"""


def _hold_default_pose(env, steps: int) -> tuple[torch.Tensor, float]:
    """Zero actions (q_ref = default pose) for ``steps``; returns whether each env fell and the largest
    contact force on the termination shapes from any counterpart [N]."""
    fell = torch.zeros(env.num_envs, dtype=torch.bool)
    peak = 0.0
    actions = torch.zeros(env.num_envs, env.num_actions)
    for _ in range(steps):
        _, _, done, extras = env.step(actions)
        fell |= done & ~extras["time_outs"]
        peak = max(peak, float(env.sim.termination_contact_force.norm(dim=-1).max()))
    return fell, peak


def test_a_prop_pressing_on_the_base_is_not_a_fall(tmp_path):
    block = tmp_path / "block.usda"
    block.write_text(BLOCK_USDA)
    env = make_env(1, overrides=[f'env.props.scenes=["{block}"]', "env.props.offset=[0.0, 0.0, 0.0]",
                                 "env.robot.init_base_vel=0.0", "env.robot.init_yaw=[0.0, 0.0]"])
    fell, peak = _hold_default_pose(env, 50)
    # the block rests on the base (its weight, 29 N, presses there) and the robot stands
    assert peak > 10.0, f"the block never pressed on the base (largest force {peak:.2f} N)"
    assert not fell.any()
    assert float(env.sim.termination_terrain_force.norm(dim=-1).max()) < 1.0


def test_the_base_touching_the_ground_is_a_fall():
    # rolled 150 degrees just above the ground: the base lands on its back and then rolls over. The
    # height rule is off and the tilt limit (3 rad) fires only once it lies upside down.
    overrides = ["env.terminations.max_tilt=3.0", "env.terminations.min_base_height=0.0", "env.robot.init_height=0.15",
                 "env.robot.init_base_vel=0.0"]
    trace = {}
    for contact in (True, False):
        env = make_env(1, overrides=[*overrides, f"env.terminations.base_contact={str(contact).lower()}"])
        q, qd = env.sim.joint_q.clone(), env.sim.joint_qd.clone()
        half = math.radians(150.0) / 2
        q[:, 3:7] = torch.tensor([math.sin(half), 0.0, 0.0, math.cos(half)])  # xyzw, about x
        env.sim.write_state(torch.ones(1, dtype=torch.bool), q, qd)
        rows = []
        for _ in range(20):
            _, _, done, _ = env.step(torch.zeros(1, env.num_actions))
            rows.append((bool(done[0]), float(env.sim.termination_terrain_force.norm(dim=-1).max())))
            if done[0]:
                break
        trace[contact] = rows
    # the same trajectory until the base lands: with the rule, that step ends the episode; without it, a later one
    touch = next(k for k, (_, force) in enumerate(trace[False]) if force > 1.0)
    assert not trace[False][touch][0]
    assert [done for done, _ in trace[True]] == [False] * touch + [True]


def test_a_base_held_low_for_the_stated_time_is_a_fall():
    # tilt and terrain contact off: the robot sags onto its legs with no torque, and only the height rule can end it
    env = make_env(1, overrides=["env.terminations.base_contact=false", "env.terminations.max_tilt=4.0",
                                 "env.terminations.min_base_height=0.5", "env.terminations.min_base_height_s=0.2"])
    steps = math.ceil(0.2 / env.dt)
    actions = torch.zeros(1, env.num_actions)
    dones = []
    for _ in range(steps + 2):
        _, _, done, _ = env.step(actions)
        dones.append(bool(done[0]))
    # the base spawns below 0.5 m: the rule fires once it has stayed there for 0.2 s, not before
    assert dones.index(True) == steps - 1
