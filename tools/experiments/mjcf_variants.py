"""The shipped Menagerie Go2 MJCF with named parameters changed, for the sim2sim tools that tell apart what each
of its differences from the training scene costs a policy.

A label names one change, or several joined by ``+`` (``"no damping+scene feet"``):

- ``shipped``: nothing changed;
- ``ideal joints``, ``no damping``, ``no friction loss``: every leg joint's damping and/or friction loss at 0,
  as in the training scene; ``damping D``: every leg joint's damping at D N·m·s/rad;
- ``scene feet``: the feet's friction 1.0 with condim 3 (the shipped MJCF: 0.8, condim 6), as the training
  scene's feet meet its terrain;
- ``scene foot solimp``: MuJoCo's default solimp on the feet (the shipped MJCF: 0.015 1 0.022);
- ``scene cone``: a pyramidal friction cone with impratio 1 (the shipped MJCF: elliptic, 100);
- ``scene contacts``: the three above together.

The floating base, the masses, the armature and everything else stay as shipped.
"""

from __future__ import annotations

import math

__all__ = ["CHANGES", "LABELS_HELP", "changes_of", "damping_value", "label_order", "parse_labels", "variant_mjcf"]

CHANGES: dict[str, dict] = {
    "shipped": {},
    "ideal joints": {"damping": 0.0, "frictionloss": 0.0},
    "no damping": {"damping": 0.0},
    "no friction loss": {"frictionloss": 0.0},
    "scene feet": {"feet": True},
    "scene foot solimp": {"foot_solimp": True},
    "scene cone": {"cone": True},
    "scene contacts": {"feet": True, "foot_solimp": True, "cone": True},
}
"""Label -> the changes it makes: ``damping`` / ``frictionloss`` [N·m·s/rad, N·m] of every leg joint, and the flags
``feet``, ``foot_solimp``, ``cone`` (see the module docstring)."""
LABELS_HELP = ", ".join(CHANGES) + ", damping D (D in N·m·s/rad, e.g. 'damping 4'), or several joined by '+'"
SCENE_FOOT_FRICTION = (1.0, 0.02, 0.01)
"""The training scene's foot friction (sliding, torsional, rolling), as Newton compiles ``scenes/go2.usda``."""
DEFAULT_SOLIMP = (0.9, 0.95, 0.001, 0.5, 2.0)
"""MuJoCo's default solimp, the training scene's."""


def damping_value(text: str) -> float | None:
    """``text`` as a joint damping [N·m·s/rad]: a finite number >= 0, else None."""
    try:
        damping = float(text)
    except ValueError:
        return None
    return damping if math.isfinite(damping) and damping >= 0.0 else None


def changes_of(label: str) -> dict:
    """The changes a label makes (``CHANGES``' keys, ``damping D``, or several joined by ``+``; a later part wins).

    Raises ValueError naming the label if a part is neither of ``CHANGES`` nor ``damping D`` with a finite D >= 0.
    """
    changes: dict = {}
    for part in label.split("+"):
        part = part.strip()
        if part in CHANGES:
            changes.update(CHANGES[part])
            continue
        word, _, value = part.partition(" ")
        damping = damping_value(value) if word == "damping" else None
        if damping is None:
            raise ValueError(f"--mjcfs takes labels of {LABELS_HELP}, got {label!r}")
        changes["damping"] = damping
    return changes


def parse_labels(text: str) -> list[str]:
    """``--mjcfs`` text -> its labels in order without repeats; raises ValueError naming the bad label and ``text``."""
    labels = list(dict.fromkeys(m.strip() for m in text.split(",")))
    try:
        for label in labels:
            changes_of(label)
    except ValueError as err:
        raise ValueError(f"{err} in --mjcfs {text!r}") from None
    return labels


def variant_mjcf(path: str, out: str, label: str) -> str:
    """Write the MJCF at ``path`` with ``label``'s changes to ``out`` and return ``out``. The feet are the geoms with
    condim 6 (the shipped Go2's foot spheres); a label changing them on an MJCF without any raises ValueError."""
    import mujoco

    changes = changes_of(label)
    spec = mujoco.MjSpec.from_file(path)  # each joint and geom holds its default class's values
    for joint in spec.joints:
        if joint.type != mujoco.mjtJoint.mjJNT_HINGE:
            continue
        if "damping" in changes:
            joint.damping = [changes["damping"], 0.0, 0.0]
        if "frictionloss" in changes:
            joint.frictionloss = changes["frictionloss"]
    if changes.get("feet") or changes.get("foot_solimp"):
        feet = [g for g in spec.geoms if g.condim == 6]
        if not feet:
            raise ValueError(f"{label!r} changes the feet, but {path} has no foot geoms (condim 6)")
        for geom in feet:
            if changes.get("foot_solimp"):
                geom.solimp = list(DEFAULT_SOLIMP)
            if changes.get("feet"):
                geom.friction = list(SCENE_FOOT_FRICTION)
                geom.condim = 3
    if changes.get("cone"):
        spec.option.cone = mujoco.mjtCone.mjCONE_PYRAMIDAL
        spec.option.impratio = 1.0
    with open(out, "w") as f:
        f.write(spec.to_xml())
    return out


def label_order(label: str) -> tuple[int, float, str]:
    """Sort key of labels in the tables: ``CHANGES`` in its order, then ``damping D`` by D, then any other."""
    if label in CHANGES:
        return 0, float(list(CHANGES).index(label)), ""
    try:
        changes = changes_of(label)
    except ValueError:
        return 2, 0.0, label
    return (1, changes["damping"], "") if list(changes) == ["damping"] else (2, 0.0, label)
