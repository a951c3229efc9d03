"""Build the Newton model: the robot's USD scene replicated into one world per env, plus terrain."""

from __future__ import annotations

import fnmatch
import os
from dataclasses import dataclass
from importlib import resources

import numpy as np

from .config import ConfigError, EnvCfg, RobotCfg
from .terrain import TerrainMap, add_terrain_shape, generate_terrain

__all__ = ["RobotLayout", "SceneModel", "build_scene", "resolve_scene_path"]


@dataclass
class RobotLayout:
    """Where one robot's entries sit inside every world of the replicated model.

    A world holds the robot first and then its props, so the robot's local indices are the same
    in every world and the strides count the whole world.
    """

    joint_names: list[str]
    """Actuated joints, in model (and action) order."""
    coord_stride: int
    coord_offset: int
    """Joint coordinates per world, and the first actuated one (after the 7 of the free base)."""
    dof_stride: int
    dof_offset: int
    body_stride: int
    base_body: int
    foot_bodies: list[int]
    """Local body index of each foot's body (the feet are shapes on the calves)."""
    foot_shapes: list[int]
    penalized_shapes: list[int]
    termination_shapes: list[int]
    shape_stride: int
    articulation_stride: int
    """Articulations per world (the robot's is the first)."""
    default_joint_pos: np.ndarray
    torque_limits: np.ndarray
    joint_limits: np.ndarray
    """Lower and upper position limit of each actuated joint, shape (joints, 2) [rad]."""
    base_mass: float

    @property
    def joint_coords(self) -> slice:
        """The actuated joints' entries among one world's coordinates (``joint_q``)."""
        return slice(self.coord_offset, self.coord_offset + len(self.joint_names))

    @property
    def joint_dofs(self) -> slice:
        """The actuated joints' entries among one world's DoFs (``joint_qd``, ``joint_f``, joint properties)."""
        return slice(self.dof_offset, self.dof_offset + len(self.joint_names))


@dataclass
class SceneModel:
    model: object
    """The finalized ``newton.Model``."""
    layout: RobotLayout
    terrain: TerrainMap | None
    spawn_origins: np.ndarray
    """Initial xy position of every env [m], shape (envs, 2)."""
    terrain_shapes: list[int]
    """Model indices of the ground's shapes (plane or heightfield, shared by every world): the only
    counterparts whose contact with a termination shape is a fall."""


def resolve_scene_path(scene: str) -> str:
    """A path as given, else a file of the packaged ``scenes/`` folder."""
    if os.path.isfile(scene):
        return scene
    packaged = os.path.join(str(resources.files("hfplp_newton.scenes")), scene)
    if os.path.isfile(packaged):
        return packaged
    raise ConfigError(f"env.robot.scene: USD scene {scene!r} not found (neither a file nor one of the packaged scenes)")


def _relative(label: str, root: str) -> str:
    return label[len(root) :] if label.startswith(root) else label.lstrip("/")


def _match(names: list[str], patterns: list[str], key: str, what: str) -> list[int]:
    """Indices of ``names`` matched by each pattern in order; a pattern matching nothing is an error."""
    out: list[int] = []
    for pattern in patterns:
        hits = [
            i
            for i, name in enumerate(names)
            if fnmatch.fnmatchcase(name, pattern) or ("/" not in pattern and fnmatch.fnmatchcase(name.rsplit("/", 1)[-1], pattern))
        ]
        if not hits:
            raise ConfigError(f"{key}: {pattern!r} matches no {what}; the {what}s are: {', '.join(names)}")
        out.extend(h for h in hits if h not in out)
    return out


def _per_joint(values: dict[str, float], joint_names: list[str], key: str) -> np.ndarray:
    out = []
    for name in joint_names:
        match = next((v for pattern, v in values.items() if fnmatch.fnmatchcase(name, pattern)), None)
        if match is None:
            raise ConfigError(f"{key}: no entry matches joint {name!r}; joints are: {', '.join(joint_names)}")
        out.append(match)
    return np.asarray(out, dtype=np.float32)


def _load_robot(cfg: RobotCfg):
    import newton

    robot = newton.ModelBuilder()
    newton.solvers.SolverMuJoCo.register_custom_attributes(robot)
    robot.add_usd(resolve_scene_path(cfg.scene), enable_self_collisions=False)
    if robot.articulation_count != 1:
        raise ConfigError(f"env.robot.scene must hold exactly one articulation, found {robot.articulation_count}")
    if robot.joint_type[0] != newton.JointType.FREE:
        raise ConfigError("env.robot.scene: the articulation's root must be floating (a free joint)")
    return robot


def _robot_layout(robot, cfg: RobotCfg) -> RobotLayout:
    root = "/" + robot.body_label[0].strip("/").split("/")[0] + "/"
    bodies = [_relative(label, root) for label in robot.body_label]
    shapes = [_relative(label, root) for label in robot.shape_label]
    joint_names = [_relative(label, root).rsplit("/", 1)[-1] for label in robot.joint_label[1:]]
    if len(robot.joint_q) - 7 != len(joint_names) or len(robot.joint_qd) - 6 != len(joint_names):
        raise ConfigError("env.robot.scene: every joint but the free base must have one degree of freedom")
    base_matches = _match(bodies, [cfg.base_body], "env.robot.base_body", "body")
    if len(base_matches) != 1:
        raise ConfigError(f"env.robot.base_body: {cfg.base_body!r} must match one body, matched {len(base_matches)}")
    base = base_matches[0]
    foot_shapes = _match(shapes, cfg.foot_shapes, "env.robot.foot_shapes", "shape")
    if len(foot_shapes) != len(cfg.foot_shapes):
        raise ConfigError(f"env.robot.foot_shapes: each entry must match one shape, got {foot_shapes}")
    lower = np.asarray(robot.joint_limit_lower[6:], dtype=np.float32)
    upper = np.asarray(robot.joint_limit_upper[6:], dtype=np.float32)
    return RobotLayout(
        joint_names=joint_names,
        coord_stride=len(robot.joint_q),
        coord_offset=7,
        dof_stride=len(robot.joint_qd),
        dof_offset=6,
        body_stride=robot.body_count,
        base_body=base,
        foot_bodies=[int(robot.shape_body[s]) for s in foot_shapes],
        foot_shapes=foot_shapes,
        penalized_shapes=_match(shapes, cfg.penalized_contact_shapes, "env.robot.penalized_contact_shapes", "shape"),
        termination_shapes=_match(
            shapes, cfg.termination_contact_shapes, "env.robot.termination_contact_shapes", "shape"
        ),
        shape_stride=robot.shape_count,
        articulation_stride=1,
        default_joint_pos=_per_joint(cfg.default_joint_pos, joint_names, "env.robot.default_joint_pos"),
        torque_limits=_per_joint(cfg.torque_limits, joint_names, "env.robot.torque_limits"),
        joint_limits=np.stack([lower, upper], axis=1),
        base_mass=float(robot.body_mass[base]),
    ), shapes


def _configure_robot(robot, layout: RobotLayout, shapes: list[str], cfg: RobotCfg) -> None:
    import newton

    collide = set(_match(shapes, cfg.terrain_collision_shapes, "env.robot.terrain_collision_shapes", "shape"))
    flag = int(newton.ShapeFlags.COLLIDE_SHAPES)
    for s in range(robot.shape_count):
        if s not in collide:
            # Only these shapes touch terrain; each extra MuJoCo geom type against the heightfield costs
            # a CCD kernel and a minute of compile time on a fresh GPU.
            robot.shape_flags[s] = int(robot.shape_flags[s]) & ~flag
    n = len(layout.joint_names)
    if cfg.joint_damping is not None:
        robot.joint_damping[6 : 6 + n] = [cfg.joint_damping] * n
    if cfg.joint_friction is not None:
        robot.joint_friction[6 : 6 + n] = [cfg.joint_friction] * n
    robot.joint_q[0:7] = [0.0, 0.0, cfg.init_height, 0.0, 0.0, 0.0, 1.0]
    robot.joint_q[7 : 7 + n] = layout.default_joint_pos.tolist()


def _add_props(world, layout: RobotLayout, props) -> None:
    """Append the prop scenes to the world builder (after the robot) and widen the strides."""
    import warp as wp

    if len(props.offset) != 3:
        raise ConfigError(f"env.props.offset must have 3 entries, got {props.offset}")
    for scene in props.scenes:
        first = world.joint_count
        world.add_usd(resolve_scene_path(scene), xform=wp.transform(wp.vec3(*props.offset), wp.quat_identity()))
        loose = [j for j in range(first, world.joint_count) if world.joint_articulation[j] < 0]
        if loose:
            # joints to the world outside any articulation would escape forward kinematics at resets
            world.add_articulation(loose)
    layout.coord_stride = len(world.joint_q)
    layout.dof_stride = len(world.joint_qd)
    layout.body_stride = world.body_count
    layout.shape_stride = world.shape_count
    layout.articulation_stride = world.articulation_count


def _spawn_origins(num_envs: int, terrain: TerrainMap | None, spacing: float = 2.0) -> np.ndarray:
    if terrain is None:
        side = int(np.ceil(np.sqrt(num_envs)))
        idx = np.arange(num_envs)
        return np.stack([(idx // side) * spacing, (idx % side) * spacing], axis=1).astype(np.float64)
    return np.zeros((num_envs, 2))


def build_scene(cfg: EnvCfg, device: str) -> SceneModel:
    """Finalize the model for ``cfg.num_envs`` worlds on ``device``.

    With heightfield terrain every env starts at the centre of a sub-terrain; the env places it
    there at its first reset, following the terrain curriculum.
    """
    import newton
    import warp as wp

    if cfg.num_envs < 1:
        raise ConfigError(f"env.num_envs must be at least 1, got {cfg.num_envs}")
    if cfg.terrain.kind not in ("plane", "heightfield"):
        raise ConfigError(f"env.terrain.kind must be 'plane' or 'heightfield', got {cfg.terrain.kind!r}")
    robot = _load_robot(cfg.robot)
    layout, shapes = _robot_layout(robot, cfg.robot)
    _configure_robot(robot, layout, shapes, cfg.robot)
    _add_props(robot, layout, cfg.props)

    terrain = generate_terrain(cfg.terrain) if cfg.terrain.kind == "heightfield" else None
    origins = _spawn_origins(cfg.num_envs, terrain)
    builder = newton.ModelBuilder()
    newton.solvers.SolverMuJoCo.register_custom_attributes(builder)
    xforms = [wp.transform(wp.vec3(float(x), float(y), 0.0), wp.quat_identity()) for x, y in origins]
    builder.replicate(robot, cfg.num_envs, xforms=xforms)
    first_ground_shape = builder.shape_count
    if terrain is None:
        ground = builder.default_shape_cfg.copy()
        ground.mu = cfg.terrain.friction
        builder.add_ground_plane(cfg=ground)
    else:
        add_terrain_shape(builder, terrain, cfg.terrain)
    terrain_shapes = list(range(first_ground_shape, builder.shape_count))
    model = builder.finalize(device=device)
    return SceneModel(model=model, layout=layout, terrain=terrain, spawn_origins=origins, terrain_shapes=terrain_shapes)
