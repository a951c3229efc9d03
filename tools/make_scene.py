"""Author a UsdPhysics robot scene from an MJCF file.

Newton's MJCF importer parses the model; this tool writes what it parsed as a flat USD articulation:
one rigid body prim per link (world pose at q = 0, UsdPhysics.MassAPI with the link's inertia),
its collision primitives as children, revolute joints with limits, and Newton's joint attributes
(armature, damping, friction). Nothing is downloaded; the output is plain ``.usda`` that usdview,
Omniverse and ``ModelBuilder.add_usd`` open.

Usage:
    python tools/make_scene.py scenes/go2_mjcf/go2.xml scenes/go2.usda
    python tools/make_scene.py --pendulum scenes/impact_pendulum.usda
"""

from __future__ import annotations

import argparse
import math
import os
import sys

import numpy as np

__all__ = ["mjcf_to_usd", "pendulum_usd"]


def _short(label: str) -> str:
    return label.rsplit("/", 1)[-1]


def _quat_xyzw_to_gf(q):
    from pxr import Gf

    return Gf.Quatf(float(q[3]), Gf.Vec3f(float(q[0]), float(q[1]), float(q[2])))


def _principal_axes(inertia: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Diagonal inertia and the rotation (xyzw quaternion) of its principal axes in the body frame."""
    values, vectors = np.linalg.eigh(inertia)
    if np.linalg.det(vectors) < 0.0:
        vectors[:, 0] = -vectors[:, 0]
    return values, _matrix_to_quat_xyzw(vectors)


def _matrix_to_quat_xyzw(m: np.ndarray) -> np.ndarray:
    trace = m[0, 0] + m[1, 1] + m[2, 2]
    if trace > 0.0:
        s = 0.5 / math.sqrt(trace + 1.0)
        q = [(m[2, 1] - m[1, 2]) * s, (m[0, 2] - m[2, 0]) * s, (m[1, 0] - m[0, 1]) * s, 0.25 / s]
    elif m[0, 0] > m[1, 1] and m[0, 0] > m[2, 2]:
        s = 2.0 * math.sqrt(1.0 + m[0, 0] - m[1, 1] - m[2, 2])
        q = [0.25 * s, (m[0, 1] + m[1, 0]) / s, (m[0, 2] + m[2, 0]) / s, (m[2, 1] - m[1, 2]) / s]
    elif m[1, 1] > m[2, 2]:
        s = 2.0 * math.sqrt(1.0 + m[1, 1] - m[0, 0] - m[2, 2])
        q = [(m[0, 1] + m[1, 0]) / s, 0.25 * s, (m[1, 2] + m[2, 1]) / s, (m[0, 2] - m[2, 0]) / s]
    else:
        s = 2.0 * math.sqrt(1.0 + m[2, 2] - m[0, 0] - m[1, 1])
        q = [(m[0, 2] + m[2, 0]) / s, (m[1, 2] + m[2, 1]) / s, 0.25 * s, (m[1, 0] - m[0, 1]) / s]
    q = np.asarray(q)
    return q / np.linalg.norm(q)


def _set_pose(xformable, p, q_xyzw):
    from pxr import Gf

    xformable.AddTranslateOp().Set(Gf.Vec3d(*map(float, p)))
    xformable.AddOrientOp().Set(_quat_xyzw_to_gf(q_xyzw))


def _author_shape(stage, path: str, geo_type: int, scale, xform, material):
    """One collision primitive; returns False for shape types this tool does not author."""
    import newton
    from pxr import Gf, UsdGeom, UsdPhysics, UsdShade

    p, q = xform[:3], xform[3:]
    if geo_type == newton.GeoType.BOX:
        prim = UsdGeom.Cube.Define(stage, path)
        prim.CreateSizeAttr(2.0)
        _set_pose(prim, p, q)
        prim.AddScaleOp().Set(Gf.Vec3f(*map(float, scale)))
    elif geo_type == newton.GeoType.SPHERE:
        prim = UsdGeom.Sphere.Define(stage, path)
        prim.CreateRadiusAttr(float(scale[0]))
        _set_pose(prim, p, q)
    elif geo_type in (newton.GeoType.CAPSULE, newton.GeoType.CYLINDER):
        cls = UsdGeom.Capsule if geo_type == newton.GeoType.CAPSULE else UsdGeom.Cylinder
        prim = cls.Define(stage, path)
        prim.CreateRadiusAttr(float(scale[0]))
        prim.CreateHeightAttr(2.0 * float(scale[1]))
        prim.CreateAxisAttr("Z")
        _set_pose(prim, p, q)
    else:
        return False
    UsdPhysics.CollisionAPI.Apply(prim.GetPrim())
    UsdShade.MaterialBindingAPI.Apply(prim.GetPrim()).Bind(
        material, UsdShade.Tokens.weakerThanDescendants, "physics"
    )
    return True


def mjcf_to_usd(mjcf_path: str, usd_path: str, robot_name: str | None = None) -> dict[str, int]:
    """Convert an MJCF robot into a UsdPhysics articulation written atomically to ``usd_path``.

    Args:
        mjcf_path: Source MJCF file.
        usd_path: Destination ``.usda``/``.usd`` file.
        robot_name: Root prim name; defaults to the MJCF file stem.

    Returns:
        Counts of authored bodies, joints and shapes.

    Raises:
        FileNotFoundError: If ``mjcf_path`` does not exist.
        ValueError: If the model holds a joint type other than free or revolute.
    """
    import newton
    import warp as wp
    from pxr import Gf, Sdf, Usd, UsdGeom, UsdPhysics, UsdShade

    if not os.path.isfile(mjcf_path):
        raise FileNotFoundError(f"MJCF file not found: {mjcf_path!r}")
    robot_name = robot_name or os.path.splitext(os.path.basename(mjcf_path))[0]

    builder = newton.ModelBuilder()
    builder.add_mjcf(mjcf_path, parse_visuals=False, enable_self_collisions=False)
    body_q = np.asarray([list(t) for t in builder.body_q], dtype=np.float64)

    stage = Usd.Stage.CreateInMemory()
    UsdGeom.SetStageUpAxis(stage, UsdGeom.Tokens.z)
    UsdGeom.SetStageMetersPerUnit(stage, 1.0)
    UsdPhysics.SetStageKilogramsPerUnit(stage, 1.0)
    root = UsdGeom.Xform.Define(stage, f"/{robot_name}")
    stage.SetDefaultPrim(root.GetPrim())
    UsdPhysics.ArticulationRootAPI.Apply(root.GetPrim())
    root.GetPrim().CreateAttribute("newton:selfCollisionEnabled", Sdf.ValueTypeNames.Bool).Set(False)
    scene = UsdPhysics.Scene.Define(stage, "/physicsScene")
    scene.CreateGravityDirectionAttr(Gf.Vec3f(0.0, 0.0, -1.0))
    scene.CreateGravityMagnitudeAttr(9.81)

    materials: dict[tuple, UsdShade.Material] = {}

    def material_for(shape: int) -> UsdShade.Material:
        key = (
            round(builder.shape_material_mu[shape], 6),
            round(builder.shape_material_mu_torsional[shape], 6),
            round(builder.shape_material_mu_rolling[shape], 6),
        )
        if key not in materials:
            mat = UsdShade.Material.Define(stage, f"/{robot_name}/materials/friction_{len(materials)}")
            api = UsdPhysics.MaterialAPI.Apply(mat.GetPrim())
            api.CreateStaticFrictionAttr(key[0])
            api.CreateDynamicFrictionAttr(key[0])
            api.CreateRestitutionAttr(0.0)
            mat.GetPrim().CreateAttribute("newton:torsionalFriction", Sdf.ValueTypeNames.Float).Set(key[1])
            mat.GetPrim().CreateAttribute("newton:rollingFriction", Sdf.ValueTypeNames.Float).Set(key[2])
            materials[key] = mat
        return materials[key]

    body_paths = []
    for b, label in enumerate(builder.body_label):
        path = f"/{robot_name}/{_short(label)}"
        xf = UsdGeom.Xform.Define(stage, path)
        _set_pose(xf, body_q[b, :3], body_q[b, 3:])
        UsdPhysics.RigidBodyAPI.Apply(xf.GetPrim())
        mass = UsdPhysics.MassAPI.Apply(xf.GetPrim())
        mass.CreateMassAttr(float(builder.body_mass[b]))
        mass.CreateCenterOfMassAttr(Gf.Vec3f(*map(float, builder.body_com[b])))
        diag, axes = _principal_axes(np.asarray(builder.body_inertia[b], dtype=np.float64).reshape(3, 3))
        mass.CreateDiagonalInertiaAttr(Gf.Vec3f(*map(float, diag)))
        mass.CreatePrincipalAxesAttr(_quat_xyzw_to_gf(axes))
        body_paths.append(path)

    n_shapes = 0
    site_flag = int(newton.ShapeFlags.SITE)
    for s in range(builder.shape_count):
        body = builder.shape_body[s]
        if body < 0 or int(builder.shape_flags[s]) & site_flag:
            continue
        path = f"{body_paths[body]}/{_short(builder.shape_label[s])}"
        xform = np.asarray(list(builder.shape_transform[s]), dtype=np.float64)
        if _author_shape(stage, path, int(builder.shape_type[s]), builder.shape_scale[s], xform, material_for(s)):
            n_shapes += 1

    n_joints = 0
    for j, label in enumerate(builder.joint_label):
        jtype = builder.joint_type[j]
        if jtype == newton.JointType.FREE:
            continue
        if jtype != newton.JointType.REVOLUTE:
            raise ValueError(f"joint {label!r}: type {jtype} is not supported (free and revolute only)")
        dof = builder.joint_qd_start[j]
        axis = np.asarray(builder.joint_axis[dof], dtype=np.float64)
        x_p = np.asarray(list(builder.joint_X_p[j]), dtype=np.float64)
        x_c = np.asarray(list(builder.joint_X_c[j]), dtype=np.float64)
        # UsdPhysics revolute joints turn about a principal axis of the joint frame: rotate the
        # frame so that its X axis is the MJCF axis.
        align = np.asarray(list(wp.quat_between_vectors(wp.vec3(1.0, 0.0, 0.0), wp.vec3(*axis))))
        q_p = np.asarray(list(wp.quat(*x_p[3:]) * wp.quat(*align)))
        q_c = np.asarray(list(wp.quat(*x_c[3:]) * wp.quat(*align)))
        joint = UsdPhysics.RevoluteJoint.Define(stage, f"/{robot_name}/joints/{_short(label)}")
        joint.CreateBody0Rel().SetTargets([body_paths[builder.joint_parent[j]]])
        joint.CreateBody1Rel().SetTargets([body_paths[builder.joint_child[j]]])
        joint.CreateLocalPos0Attr(Gf.Vec3f(*map(float, x_p[:3])))
        joint.CreateLocalRot0Attr(_quat_xyzw_to_gf(q_p))
        joint.CreateLocalPos1Attr(Gf.Vec3f(*map(float, x_c[:3])))
        joint.CreateLocalRot1Attr(_quat_xyzw_to_gf(q_c))
        joint.CreateAxisAttr("X")
        joint.CreateLowerLimitAttr(math.degrees(builder.joint_limit_lower[dof]))
        joint.CreateUpperLimitAttr(math.degrees(builder.joint_limit_upper[dof]))
        prim = joint.GetPrim()
        # USD angles are degrees, so a damping per radian is authored per degree.
        for name, value in (
            ("newton:armature", builder.joint_armature[dof]),
            ("newton:damping", math.radians(builder.joint_damping[dof])),
            ("newton:friction", builder.joint_friction[dof]),
        ):
            prim.CreateAttribute(name, Sdf.ValueTypeNames.Float).Set(float(value))
        n_joints += 1

    from hfplp_newton.io import atomic_write_text

    atomic_write_text(usd_path, stage.GetRootLayer().ExportToString())
    return {"bodies": len(body_paths), "joints": n_joints, "shapes": n_shapes}


def pendulum_usd(
    usd_path: str, pivot=(3.0, 0.0, 1.3), length: float = 1.0, bob_radius: float = 0.08, bob_mass: float = 5.0
) -> None:
    """Author the impact pendulum of Table I: a bob on a rigid massless rope, hinged to the world about x.

    Hanging straight, the bob's centre is ``length`` below ``pivot`` (world frame, relative to the
    env's spawn point when used as a prop); it swings in the y-z plane, across a robot walking along x.
    The rope is drawn but does not collide; the bob's mass is set per env by the impact experiment.
    """
    from pxr import Gf, Sdf, Usd, UsdGeom, UsdPhysics

    if length <= 0.0 or bob_radius <= 0.0 or bob_mass <= 0.0:
        raise ValueError(f"length, bob_radius and bob_mass must be positive, got {length}, {bob_radius}, {bob_mass}")
    stage = Usd.Stage.CreateInMemory()
    UsdGeom.SetStageUpAxis(stage, UsdGeom.Tokens.z)
    UsdGeom.SetStageMetersPerUnit(stage, 1.0)
    UsdPhysics.SetStageKilogramsPerUnit(stage, 1.0)
    root = UsdGeom.Xform.Define(stage, "/pendulum")
    stage.SetDefaultPrim(root.GetPrim())
    px, py, pz = map(float, pivot)
    bob = UsdGeom.Xform.Define(stage, "/pendulum/bob")
    _set_pose(bob, (px, py, pz - length), (0.0, 0.0, 0.0, 1.0))
    UsdPhysics.RigidBodyAPI.Apply(bob.GetPrim())
    mass = UsdPhysics.MassAPI.Apply(bob.GetPrim())
    mass.CreateMassAttr(bob_mass)
    mass.CreateCenterOfMassAttr(Gf.Vec3f(0.0, 0.0, 0.0))
    inertia = 0.4 * bob_mass * bob_radius**2
    mass.CreateDiagonalInertiaAttr(Gf.Vec3f(inertia, inertia, inertia))
    sphere = UsdGeom.Sphere.Define(stage, "/pendulum/bob/weight")
    sphere.CreateRadiusAttr(bob_radius)
    UsdPhysics.CollisionAPI.Apply(sphere.GetPrim())
    rope = UsdGeom.Cylinder.Define(stage, "/pendulum/bob/rope")
    rope.CreateRadiusAttr(0.005)
    rope.CreateHeightAttr(length)
    rope.CreateAxisAttr("Z")
    _set_pose(rope, (0.0, 0.0, length / 2.0), (0.0, 0.0, 0.0, 1.0))
    hinge = UsdPhysics.RevoluteJoint.Define(stage, "/pendulum/hinge")
    hinge.CreateBody1Rel().SetTargets([Sdf.Path("/pendulum/bob")])
    hinge.CreateLocalPos0Attr(Gf.Vec3f(px, py, pz))
    hinge.CreateLocalRot0Attr(Gf.Quatf(1.0))
    hinge.CreateLocalPos1Attr(Gf.Vec3f(0.0, 0.0, length))
    hinge.CreateLocalRot1Attr(Gf.Quatf(1.0))
    hinge.CreateAxisAttr("X")
    # A world-anchored articulation is rooted at its joint to the world.
    UsdPhysics.ArticulationRootAPI.Apply(hinge.GetPrim())

    from hfplp_newton.io import atomic_write_text

    atomic_write_text(usd_path, stage.GetRootLayer().ExportToString())


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("mjcf", nargs="?", help="source MJCF file")
    parser.add_argument("usd", help="destination .usda file")
    parser.add_argument("--name", default=None, help="root prim name (default: MJCF file stem)")
    parser.add_argument("--pendulum", action="store_true", help="write the impact pendulum prop instead")
    args = parser.parse_args(argv)
    try:
        if args.pendulum:
            pendulum_usd(args.usd)
            print(f"wrote {args.usd}: impact pendulum")
            return 0
        if args.mjcf is None:
            raise ValueError("give the source MJCF file (or --pendulum)")
        counts = mjcf_to_usd(args.mjcf, args.usd, args.name)
    except (FileNotFoundError, ValueError) as err:
        print(f"error: {err}", file=sys.stderr)
        return 2
    print(f"wrote {args.usd}: {counts['bodies']} bodies, {counts['joints']} joints, {counts['shapes']} shapes")
    return 0


if __name__ == "__main__":
    sys.exit(main())
