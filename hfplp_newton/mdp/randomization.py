"""Domain randomization: model properties once per env at creation, actuator factors at each reset."""

from __future__ import annotations

import numpy as np
import torch

from ..config import ConfigError, DomainRandCfg

__all__ = ["randomize_actuator", "randomize_model"]


def _check(bounds: list[float], key: str, positive: bool = False) -> None:
    if len(bounds) != 2 or bounds[0] > bounds[1] or (positive and bounds[0] < 0.0):
        kind = "non-negative " if positive else ""
        raise ConfigError(f"env.domain_rand.{key} must be a {kind}[min, max] range, got {bounds}")


def randomize_model(model, layout, num_envs: int, cfg: DomainRandCfg, seed: int) -> None:
    """Sample per-env friction, base mass, base COM and the joints' damping, friction loss and armature
    into the model, before the solver is built (MuJoCo-Warp keeps them per world).

    Also validates the reset-time ranges, so that :func:`randomize_actuator` need not on every reset.
    """
    for key, positive in (("friction", True), ("added_mass", False), ("com_shift", False), ("joint_damping", True),
                          ("joint_friction", True), ("armature_factor", True)):
        _check(getattr(cfg, key), key, positive)
    for key in ("motor_strength", "kp_factor", "kd_factor"):
        _check(getattr(cfg, key), key, positive=True)
    rng = np.random.default_rng(seed)
    n, lay = num_envs, layout

    mu = model.shape_material_mu.numpy()
    friction = rng.uniform(*cfg.friction, size=n).astype(np.float32)
    robot_shapes = n * lay.shape_stride
    mu[:robot_shapes] = np.repeat(friction, lay.shape_stride)
    model.shape_material_mu.assign(mu)
    if cfg.friction_priority:
        # at equal priority MuJoCo gives a contact the larger of its two geoms' frictions, so a draw below the
        # terrain's is inert; a higher priority makes the drawn friction the contact's (the worlds' solref,
        # solimp and condim equal the terrain's, so nothing else of a contact changes)
        priority = model.mujoco.geom_priority.numpy()
        priority[:robot_shapes] = 1
        model.mujoco.geom_priority.assign(priority)

    added = rng.uniform(*cfg.added_mass, size=n).astype(np.float32)
    mass = model.body_mass.numpy().reshape(n, lay.body_stride)
    base_mass = mass[:, lay.base_body] + added
    if (base_mass <= 0.0).any():
        raise ConfigError(f"env.domain_rand.added_mass {cfg.added_mass} makes a base mass non-positive")
    mass[:, lay.base_body] = base_mass
    model.body_mass.assign(mass.reshape(-1))
    inv = model.body_inv_mass.numpy().reshape(n, lay.body_stride)
    inv[:, lay.base_body] = 1.0 / base_mass
    model.body_inv_mass.assign(inv.reshape(-1))

    com = model.body_com.numpy().reshape(n, lay.body_stride, 3)
    com[:, lay.base_body] += rng.uniform(*cfg.com_shift, size=(n, 3)).astype(np.float32)
    model.body_com.assign(com.reshape(-1, 3))

    joints = lay.joint_dofs
    for name, bounds, scale in (("joint_damping", cfg.joint_damping, False), ("joint_friction", cfg.joint_friction, False),
                                ("joint_armature", cfg.armature_factor, True)):
        values = getattr(model, name).numpy().reshape(n, lay.dof_stride)
        sample = rng.uniform(*bounds, size=(n, len(lay.joint_names))).astype(np.float32)
        values[:, joints] = values[:, joints] * sample if scale else sample
        getattr(model, name).assign(values.reshape(-1))


def randomize_actuator(actuator, env_mask: torch.Tensor, cfg: DomainRandCfg, generator: torch.Generator) -> None:
    """Resample motor strength and Kp/Kd factors of the masked envs around their nominal gains.

    The ranges were validated by :func:`randomize_model` at creation.
    """
    rows = env_mask.to(torch.bool)[:, None]
    shape = actuator.kp.shape
    device = actuator.kp.device

    def resample(target: torch.Tensor, nominal, bounds: list[float]) -> None:
        # drawn for every env and kept where masked: no host synchronization
        u = torch.rand(shape, generator=generator, device=device)
        target.copy_(torch.where(rows, nominal * (bounds[0] + (bounds[1] - bounds[0]) * u), target))

    resample(actuator.motor_strength, 1.0, cfg.motor_strength)
    resample(actuator.kp, actuator.kp_nominal, cfg.kp_factor)
    resample(actuator.kd, actuator.kd_nominal, cfg.kd_factor)
