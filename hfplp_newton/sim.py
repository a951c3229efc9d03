"""The physics of one policy step: hybrid actuator, base disturbances and MuJoCo-Warp, as a Warp graph.

:class:`Simulation` owns the Newton model, solver, states and contact sensors. Everything the env
reads (joint and body state, contact forces, applied torques, disturbance forces) is a torch tensor
that views the Warp array in place, so nothing is copied between physics and learning.
"""

from __future__ import annotations

import copy
import math
import sys

import numpy as np
import torch
import warp as wp

from .actuator import HybridActuator
from .config import ConfigError, EnvCfg
from .device import compile_to_cubin
from .disturbance import DisturbanceGenerator
from .kernels import sample_height_scan, sample_heights_at_points
from .mdp.randomization import randomize_model
from .scene import build_scene

__all__ = ["ContactCapacityError", "Simulation"]

GRAVITY = 9.81


def _capacity_bits() -> int:
    """Overflow bits that mean dropped contacts or constraints (not merely unconverged iterations)."""
    import mujoco_warp as mjw
    from newton.solvers import SolverMuJoCo

    t = mjw.OverflowType
    bits = t.NEFC | t.NJMAX_NNZ | t.BROADPHASE | t.NARROWPHASE | t.HFIELD
    return int(bits) | int(SolverMuJoCo.OverflowBits.CONTACT_PIPELINE) | int(SolverMuJoCo.OverflowBits.SOLVER_NCONMAX)


class ContactCapacityError(RuntimeError):
    """MuJoCo-Warp dropped contacts: the per-world contact capacity is too small."""


def _world_indices(num_envs: int, stride: int, local: list[int]) -> list[int]:
    return [w * stride + i for w in range(num_envs) for i in local]


class Simulation:
    """Newton model and solver for ``cfg.num_envs`` worlds, stepped one policy step per :meth:`step`."""

    def __init__(self, cfg: EnvCfg, device: str):
        import newton
        from newton.sensors import SensorContact

        if cfg.sim.dt <= 0.0 or cfg.sim.decimation < 1:
            raise ConfigError(f"env.sim.dt must be > 0 and env.sim.decimation >= 1, got {cfg.sim.dt}, {cfg.sim.decimation}")
        if cfg.sim.on_contact_overflow not in ("count", "raise"):
            raise ConfigError(f"env.sim.on_contact_overflow must be 'count' or 'raise', got {cfg.sim.on_contact_overflow!r}")
        if cfg.sim.nconmax < 1 or cfg.sim.njmax < 1:
            raise ConfigError(f"env.sim.nconmax and env.sim.njmax must be positive, got {cfg.sim.nconmax}, {cfg.sim.njmax}")
        if cfg.sim.cone not in ("pyramidal", "elliptic"):
            raise ConfigError(f"env.sim.cone must be 'pyramidal' or 'elliptic', got {cfg.sim.cone!r}")
        if not (math.isfinite(cfg.sim.impratio) and cfg.sim.impratio >= 1.0):
            raise ConfigError(f"env.sim.impratio must be a finite number >= 1, got {cfg.sim.impratio}")
        self.cfg = cfg
        self.device = device
        self.num_envs = n = cfg.num_envs
        self.decimation = cfg.sim.decimation
        self.substep_dt = cfg.sim.dt
        self.dt = cfg.sim.dt * cfg.sim.decimation

        compile_to_cubin(device)
        scene = build_scene(cfg, device)
        self.model = scene.model
        self.layout = lay = scene.layout
        self.terrain = scene.terrain
        self.spawn_origins = scene.spawn_origins
        self.num_joints = len(lay.joint_names)
        # one world's bodies as the scene built them, before the domain randomization draws each world's own
        self.nominal_body_mass = self.model.body_mass.numpy()[: lay.body_stride].copy()
        """[kg] world 0's body masses before randomization (what every world's robot is nominally)."""
        self.nominal_body_com = self.model.body_com.numpy()[: lay.body_stride].copy()
        """[m] world 0's body COMs in their body frames before randomization."""
        randomize_model(self.model, lay, n, cfg.domain_rand, cfg.seed)

        self.solver = newton.solvers.SolverMuJoCo(
            self.model,
            use_mujoco_contacts=cfg.sim.use_mujoco_contacts,
            nconmax=cfg.sim.nconmax,
            njmax=cfg.sim.njmax,
            iterations=cfg.sim.iterations,
            ls_iterations=cfg.sim.ls_iterations,
            cone=cfg.sim.cone,
            impratio=cfg.sim.impratio,
        )
        if self.solver.mjw_model.nu != 0:
            raise ConfigError(
                f"env.robot.scene defines {self.solver.mjw_model.nu} MuJoCo actuators; the hybrid actuator must be the "
                "only source of joint torque, so the scene must not carry motors or drives"
            )
        # A capped solver iteration count is a speed setting here, not an error worth a print per step.
        import mujoco_warp as mjw

        self.solver.mjw_model.opt.warn_overflow &= ~int(mjw.OverflowType.ITERATIONS | mjw.OverflowType.LS_ITERATIONS)
        self._capacity_bits = _capacity_bits()
        # With MuJoCo's own collision detection the pipeline only lends its contact buffer to the
        # sensors, so its triangle-pair workspace (GBs at 16k worlds on heightfields) stays minimal.
        self.collision_pipeline = newton.CollisionPipeline(
            self.model,
            rigid_contact_max=self.solver.get_max_contact_count(),
            soft_contact_max=0,
            max_triangle_pairs=1_000_000 if cfg.sim.use_mujoco_contacts else None,
        )
        self.contacts = self.collision_pipeline.contacts()
        kinds = set(SensorContact.solver_observable_kinds) | {self.solver.ObservableKind.OVERFLOW}
        self.observables = self.solver.observables(kinds=kinds, contacts=self.contacts)
        # One sensor over feet, penalized and termination shapes; rows are world-major.
        self.contact_shapes = lay.foot_shapes + lay.penalized_shapes + lay.termination_shapes
        self.contact_sensor = SensorContact(
            self.model,
            sensing_shapes=_world_indices(n, lay.shape_stride, self.contact_shapes),
            request_contact_attributes=False,
        )
        # The termination shapes against the ground alone: a fall is the robot touching the terrain,
        # not a prop, a payload or a pendulum pressing on it.
        self.terrain_contact_sensor = SensorContact(
            self.model,
            sensing_shapes=_world_indices(n, lay.shape_stride, lay.termination_shapes),
            counterpart_shapes=scene.terrain_shapes,
            measure_total=False,
            request_contact_attributes=False,
        )

        self.state = self.model.state()
        self._next_state = self.model.state()
        self.control = self.model.control()
        newton.eval_fk(self.model, self.state.joint_q, self.state.joint_qd, self.state)

        base_bodies = np.arange(n) * lay.body_stride + lay.base_body
        self.wp_base_body = wp.array(base_bodies.astype(np.int32), dtype=wp.int32, device=device)
        self.actuator = HybridActuator(cfg.actuator, lay, n, device)
        self.disturbance = DisturbanceGenerator(cfg.disturbance, n, self.wp_base_body, cfg.seed, device)
        self._init_terrain_lookup()
        self._init_views()
        self.contact_overflows = 0
        """Capacity checks that found dropped contacts (``env.sim.on_contact_overflow = "count"``)."""
        self.on_first_contact_overflow = None
        """Called once, at the first dropped contacts (training saves a checkpoint there)."""
        self._graph = None
        if cfg.sim.capture_graph:
            self.capture()

    # ------------------------------------------------------------------------------------------
    # setup

    def _init_terrain_lookup(self) -> None:
        if self.terrain is None:
            heights, origin, cell = np.zeros((2, 2), np.float32), (0.0, 0.0), 1e6
        else:
            heights, origin, cell = self.terrain.heights, self.terrain.origin, self.terrain.cell_size
        self.wp_heights = wp.array(heights, dtype=wp.float32, device=self.device)
        self.heights_origin = wp.vec2(*origin)
        self.heights_cell = float(cell)

    def _init_views(self) -> None:
        n, lay = self.num_envs, self.layout
        self.joint_q = wp.to_torch(self.state.joint_q).view(n, lay.coord_stride)
        self.joint_qd = wp.to_torch(self.state.joint_qd).view(n, lay.dof_stride)
        self.body_q = wp.to_torch(self.state.body_q).view(n, lay.body_stride, 7)
        self.body_qd = wp.to_torch(self.state.body_qd).view(n, lay.body_stride, 6)
        forces = wp.to_torch(self.contact_sensor.total_force).view(n, len(self.contact_shapes), 3)
        nf, npen = len(lay.foot_shapes), len(lay.penalized_shapes)
        self.contact_force = forces
        self.foot_contact_force = forces[:, :nf]
        self.penalized_contact_force = forces[:, nf : nf + npen]
        self.termination_contact_force = forces[:, nf + npen :]
        """Total contact force on each termination shape [N], from any counterpart (terrain or prop)."""
        ground = wp.to_torch(self.terrain_contact_sensor.force_matrix)
        self._termination_ground_force = ground.view(n, len(lay.termination_shapes), -1, 3)
        self.body_mass = wp.to_torch(self.model.body_mass).view(n, lay.body_stride)
        self.body_inv_mass = wp.to_torch(self.model.body_inv_mass).view(n, lay.body_stride)
        self.overflow = wp.to_torch(self.observables.overflow)
        self.joint_damping, self.joint_friction, self.joint_armature = (
            wp.to_torch(getattr(self.model, k)).view(n, lay.dof_stride)[:, lay.joint_dofs].clone()
            for k in ("joint_damping", "joint_friction", "joint_armature")
        )
        """Each leg joint's damping [N·m·s/rad], friction loss [N·m] and armature [kg·m^2] per env, as
        domain randomization drew them at creation (the solver keeps them fixed): (envs, joints) each."""
        self.base_mass = self.body_mass[:, lay.base_body].clone()
        """Base mass with domain randomization, before any payload [kg]."""
        self.payload_mass = torch.zeros(n, device=self.joint_q.device)
        self.payload_weight = torch.zeros(n, 3, device=self.joint_q.device)
        """World-frame weight of the payload [N], shape (envs, 3)."""
        # MuJoCo-Warp warm-starts each world's solver from its last accelerations: a reset world must
        # start from rest (a NaN there would otherwise come back on every step after the reset)
        self._warmstart = wp.to_torch(self.solver.mjw_data.qacc_warmstart)
        self._fk_mask = wp.zeros(self.model.articulation_count, dtype=wp.bool, device=self.device)
        self._fk_mask_t = wp.to_torch(self._fk_mask).view(n, lay.articulation_stride)

    def nominal_mj_model(self):
        """A copy of the compiled ``MjModel`` whose robot has the scene's nominal body masses and COMs: the compiled
        model carries world 0's randomized draw, which depends on the seed and the env count."""
        lay = self.layout
        nominal = copy.copy(self.solver.mj_model)  # MuJoCo's body 0 is the world; the robot's bodies follow in order
        nominal.body_mass[1 : 1 + lay.body_stride] = self.nominal_body_mass
        nominal.body_ipos[1 : 1 + lay.body_stride] = self.nominal_body_com
        return nominal

    @property
    def termination_terrain_force(self) -> torch.Tensor:
        """Contact force of the terrain on each termination shape [N], shape (envs, shapes, 3)."""
        return self._termination_ground_force.sum(dim=2)

    # ------------------------------------------------------------------------------------------
    # stepping

    def _simulate(self) -> None:
        """Disturbance schedule, then ``decimation`` x (actuator, base force, solver step), then sensors."""
        self.disturbance.advance(self.dt)
        last = self.decimation - 1
        for k in range(self.decimation):
            self.actuator.launch(self.state.joint_q, self.state.joint_qd, self.control.joint_f)
            self.disturbance.apply(self.state.body_f, k, self.substep_dt)
            if not self.cfg.sim.use_mujoco_contacts:
                self.collision_pipeline.collide(self.state, self.contacts)
            self.solver.step(
                self.state,
                self._next_state,
                self.control,
                self.contacts,
                self.substep_dt,
                observables=self.observables if k == last else None,
            )
            if k == last and self.decimation % 2 == 1:
                self.state.assign(self._next_state)  # keep self.state the same object for the views
            else:
                self.state, self._next_state = self._next_state, self.state
        self.contact_sensor.update(None, self.contacts, observables=self.observables)
        self.terrain_contact_sensor.update(None, self.contacts, observables=self.observables)

    def capture(self) -> None:
        """(Re-)record :meth:`step` as a Warp graph; call again after reallocating any array it uses."""
        saved = [wp.clone(a) for a in (self.state.joint_q, self.state.joint_qd, self.state.body_q, self.state.body_qd)]
        self._simulate()  # compiles kernels and lets the solver allocate before recording
        with wp.ScopedCapture(device=self.device) as capture:
            self._simulate()
        self._graph = capture.graph
        for dst, src in zip(
            (self.state.joint_q, self.state.joint_qd, self.state.body_q, self.state.body_qd), saved, strict=True
        ):
            wp.copy(dst, src)

    def step(self, use_graph: bool = True) -> None:
        """Advance one policy step (``decimation`` physics substeps), replaying the graph if recorded."""
        if use_graph and self._graph is not None:
            wp.capture_launch(self._graph)
        else:
            self._simulate()

    def check_contact_capacity(self) -> int:
        """Count a step that dropped contacts (synchronizes); returns the count so far.

        With ``env.sim.on_contact_overflow = "raise"`` a drop raises :class:`ContactCapacityError`
        instead. The first drop warns once and calls :attr:`on_first_contact_overflow`.
        """
        message = self.contact_overflow_message()
        if message:
            if self.cfg.sim.on_contact_overflow == "raise":
                raise ContactCapacityError(message)
            self.contact_overflows += 1
            if self.contact_overflows == 1:
                print(f"[hfplp] warning: {message} (counted in Metrics/contact_overflows; training goes on)", file=sys.stderr, flush=True)
                if self.on_first_contact_overflow is not None:
                    self.on_first_contact_overflow()
        return self.contact_overflows

    def contact_overflow_message(self) -> str | None:
        """Why the last step dropped contacts, or None if it dropped none (synchronizes)."""
        flags = 0
        for value in self.overflow.unique().tolist():
            flags |= int(value)
        flags &= self._capacity_bits
        if not flags:
            return None
        return (
            f"MuJoCo-Warp overflowed its contact or constraint buffers (flags {flags:#x}) and dropped contacts; "
            f"raise env.sim.nconmax (now {self.cfg.sim.nconmax}) or env.sim.njmax (now {self.cfg.sim.njmax})"
        )

    # ------------------------------------------------------------------------------------------
    # state edits

    def write_state(self, env_mask: torch.Tensor, joint_q: torch.Tensor, joint_qd: torch.Tensor) -> None:
        """Set joint coordinates and velocities of the masked envs (robot and props) and refresh their bodies."""
        import newton

        mask = env_mask.to(torch.bool)
        self.joint_q.copy_(torch.where(mask[:, None], joint_q, self.joint_q))
        self.joint_qd.copy_(torch.where(mask[:, None], joint_qd, self.joint_qd))
        self._warmstart.masked_fill_(mask[:, None], 0.0)
        self._fk_mask_t.copy_(mask.unsqueeze(1).expand_as(self._fk_mask_t))
        newton.eval_fk(self.model, self.state.joint_q, self.state.joint_qd, self.state, mask=self._fk_mask)

    def set_payload(self, payload_mass: torch.Tensor) -> None:
        """Add ``payload_mass`` [kg] per env to the base (a point mass at its COM)."""
        import newton

        payload = torch.as_tensor(payload_mass, dtype=torch.float32, device=self.base_mass.device).expand(self.num_envs)
        if bool((self.base_mass + payload <= 0.0).any()):
            raise ConfigError(f"payload mass {payload.min().item():.3f} kg would make the base mass non-positive")
        self.payload_mass = payload.clone()
        self.payload_weight = torch.zeros_like(self.payload_weight)
        self.payload_weight[:, 2] = -GRAVITY * self.payload_mass
        base = self.layout.base_body
        self.body_mass[:, base] = self.base_mass + payload
        self.body_inv_mass[:, base] = 1.0 / (self.base_mass + payload)
        self.solver.notify_model_changed(newton.ModelFlags.BODY_INERTIAL_PROPERTIES)

    # ------------------------------------------------------------------------------------------
    # terrain lookups

    def height_scan(self, scan_points: wp.array, out: wp.array) -> None:
        """Terrain heights under the yaw-aligned scan pattern of every base into ``out`` (envs, points)."""
        wp.launch(
            sample_height_scan,
            dim=(self.num_envs, scan_points.shape[0]),
            inputs=[self.state.body_q, self.wp_base_body, scan_points, self.wp_heights, self.heights_origin, self.heights_cell],
            outputs=[out],
            device=self.device,
        )

    def heights_at(self, points: torch.Tensor) -> torch.Tensor:
        """Terrain height [m] under world points of shape (envs, k, 3); returns (envs, k)."""
        pts = wp.from_torch(points.contiguous(), dtype=wp.vec3)
        out = torch.empty(points.shape[:2], device=points.device, dtype=torch.float32)
        wp.launch(
            sample_heights_at_points,
            dim=tuple(points.shape[:2]),
            inputs=[pts, self.wp_heights, self.heights_origin, self.heights_cell],
            outputs=[wp.from_torch(out)],
            device=self.device,
        )
        return out
