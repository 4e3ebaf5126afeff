"""The jointed parts of a scene, with their servos: a pan-tilt camera head and a planar arm."""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from .materials import material
from .scene import VISUAL_ONLY


@dataclass
class Head:
    """What :func:`pan_tilt_head` made (PyMJCF elements)."""

    pan: Any
    tilt: Any
    camera: Any


def pan_tilt_head(
    root,
    *,
    fovy: float,
    pan_range: float = 0.3,
    tilt_range: float = 0.3,
    frequency: float = 200.0,
    link_inertia: float = 1e-3,
    link_mass: float = 0.2,
) -> Head:
    """A camera head at the origin looking along +x, turned by a pan hinge and a tilt hinge.

    Names: bodies ``pan_link`` and ``tilt_link``, hinges and position servos ``pan``
    (positive turns the view right, towards -y) and ``tilt`` (positive turns it up),
    a box geom ``head`` and the camera ``eye`` (vertical field of view ``fovy``
    degrees, image up = +z at zero tilt).

    The servos are critically damped at natural frequency ``frequency`` (rad/s) on the
    inertia each hinge turns (both links, ``link_inertia`` kg m^2 each, for pan; one for
    tilt): kp = I w^2, kv = 2 I w, so at 200 rad/s a step settles to within 1e-6 of
    its size in 0.1 s. Joint ranges: +-``pan_range`` and +-``tilt_range`` radians.
    """
    inertia = {"pos": (0, 0, 0), "mass": link_mass, "diaginertia": (link_inertia,) * 3}
    pan_link = root.worldbody.add("body", name="pan_link")
    pan = pan_link.add(
        "joint",
        name="pan",
        type="hinge",
        axis=(0, 0, -1),
        range=(-pan_range, pan_range),
        limited=True,
    )
    pan_link.add("inertial", **inertia)
    tilt_link = pan_link.add("body", name="tilt_link")
    tilt = tilt_link.add(
        "joint",
        name="tilt",
        type="hinge",
        axis=(0, -1, 0),
        range=(-tilt_range, tilt_range),
        limited=True,
    )
    tilt_link.add("inertial", **inertia)
    tilt_link.add(
        "geom",
        name="head",
        type="box",
        size=(0.04, 0.05, 0.04),
        pos=(-0.06, 0, 0),
        rgba=(0.3, 0.3, 0.35, 1),
        mass=0,
        **VISUAL_ONLY,
    )
    camera = tilt_link.add(
        "camera", name="eye", pos=(0, 0, 0), xyaxes=(0, -1, 0, 0, 0, 1), fovy=fovy
    )
    for joint, turned in ((pan, 2 * link_inertia), (tilt, link_inertia)):
        root.actuator.add(
            "position",
            name=joint.name,
            joint=joint,
            kp=turned * frequency**2,
            kv=2 * turned * frequency,
        )
    return Head(pan=pan, tilt=tilt, camera=camera)


@dataclass
class Arm:
    """What :func:`planar_arm` made (PyMJCF elements); ``eye`` is None without a camera."""

    shoulder: Any
    elbow: Any
    fingertip: Any
    eye: Any = None


def planar_arm(
    root,
    *,
    height: float,
    shoulder_range: tuple[float, float] = (-np.pi, np.pi),
    elbow_range: tuple[float, float] = (-np.radians(160), np.radians(160)),
    lengths: tuple[float, float] = (0.12, 0.12),
    base_top: float | None = None,
    tip_rgba: Sequence[float] = (0.9, 0.4, 0.2, 1),
    eye_fovy: float | None = None,
    kp: float = 3.0,
) -> Arm:
    """A two-link arm turning in the horizontal plane about a shoulder at (0, 0, ``height``).

    Names: bodies ``upper_arm`` and ``forearm``, hinges (about z) and position servos
    ``shoulder`` and ``elbow``, capsule geoms of the same names as the bodies, the
    site ``fingertip`` at the end of the forearm, a base cylinder ``base`` from the
    floor up to ``base_top`` (default: the shoulder), and with ``eye_fovy`` a camera
    ``eye`` just past the fingertip looking along the forearm (image up = +z).

    Links are ``lengths`` metres (upper arm, forearm), 1 cm in radius; joint ranges
    and the servos' command ranges are ``shoulder_range`` and ``elbow_range`` radians.
    The servos have stiffness ``kp`` N m/rad and are critically damped (MuJoCo's
    ``dampratio`` 1); the hinges have 0.002 N m s/rad damping and 0.001 kg m^2 armature.
    """
    upper, fore = lengths
    hinge = {
        "type": "hinge",
        "axis": (0, 0, 1),
        "damping": 0.002,
        "armature": 0.001,
        "limited": True,
    }
    link = material(root, "arm_link", rgba=(0.75, 0.55, 0.3, 1))
    root.worldbody.add(
        "geom",
        name="base",
        type="cylinder",
        fromto=(0, 0, 0, 0, 0, height if base_top is None else base_top),
        size=(0.015,),
        material=material(root, "arm_base", rgba=(0.3, 0.5, 0.7, 1)),
        **VISUAL_ONLY,
    )
    upper_arm = root.worldbody.add("body", name="upper_arm", pos=(0, 0, height))
    shoulder = upper_arm.add("joint", name="shoulder", range=shoulder_range, **hinge)
    upper_arm.add(
        "geom",
        name="upper_arm",
        type="capsule",
        fromto=(0, 0, 0, upper, 0, 0),
        size=(0.01,),
        material=link,
        **VISUAL_ONLY,
    )
    forearm = upper_arm.add("body", name="forearm", pos=(upper, 0, 0))
    elbow = forearm.add("joint", name="elbow", range=elbow_range, **hinge)
    forearm.add(
        "geom",
        name="forearm",
        type="capsule",
        fromto=(0, 0, 0, fore, 0, 0),
        size=(0.01,),
        material=link,
        **VISUAL_ONLY,
    )
    fingertip = forearm.add(
        "site",
        name="fingertip",
        pos=(fore, 0, 0),
        type="sphere",
        size=(0.012,),
        material=material(root, "arm_tip", rgba=tip_rgba),
    )
    eye = None
    if eye_fovy is not None:
        eye = forearm.add(
            "camera",
            name="eye",
            pos=(fore + 0.005, 0, 0),
            xyaxes=(0, -1, 0, 0, 0, 1),
            fovy=eye_fovy,
        )
    for joint, limits in ((shoulder, shoulder_range), (elbow, elbow_range)):
        root.actuator.add(
            "position",
            name=joint.name,
            joint=joint,
            kp=kp,
            dampratio=1,
            ctrllimited=True,
            ctrlrange=limits,
        )
    return Arm(shoulder=shoulder, elbow=elbow, fingertip=fingertip, eye=eye)
