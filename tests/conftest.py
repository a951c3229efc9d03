"""Shared fixtures: tiny CPU environments (few worlds, few steps), built once per test session."""

from __future__ import annotations

import os

import pytest
import warp as wp

wp.config.quiet = True
os.environ.setdefault("MPLBACKEND", "Agg")


def small_env_cfg(num_envs: int = 2, task: str = "hfplp", overrides: list[str] | None = None):
    from hfplp_newton.config import load_task

    cfg = load_task(task, ["env.terrain.kind=plane", *(overrides or [])])
    cfg.env.num_envs = num_envs
    return cfg


def make_env(num_envs: int = 2, task: str = "hfplp", overrides: list[str] | None = None):
    from hfplp_newton.env import LocomotionEnv

    return LocomotionEnv(small_env_cfg(num_envs, task, overrides).env, "cpu")


@pytest.fixture(scope="session")
def plane_env():
    """A 3-world HFPLP env on a plane; tests must not rely on its state at entry."""
    return make_env(3)
