"""Warp kernels of the simulation: hybrid actuator, base disturbances and terrain lookups."""

from .actuator import compute_hybrid_torque
from .disturbance import advance_disturbance_schedule, advance_force_curriculum, apply_base_force, reset_disturbance_schedule
from .terrain import sample_height_scan, sample_heights_at_points, terrain_height

__all__ = [
    "advance_disturbance_schedule",
    "advance_force_curriculum",
    "apply_base_force",
    "compute_hybrid_torque",
    "reset_disturbance_schedule",
    "sample_height_scan",
    "sample_heights_at_points",
    "terrain_height",
]
