"""reach: a two-link planar arm that must bring its fingertip to a target.

The arm (:func:`worlds.parts.planar_arm`, in the scene of :func:`scene`) turns in the
horizontal plane about two hinges, the shoulder (range [-180, 180] degrees) and the
elbow ([-160, 160] degrees), each held by a position actuator. Links are 0.12 m long, so the fingertip reaches 0.24 m from
the shoulder. The target is a disc of radius ``target_size`` that appears at a random
place 0.05 to 0.22 m from the shoulder and jumps to a new one every
``target_period`` steps.

Each step the actions move the actuators' commands (the angles the joints are asked
to hold) by signed steps of ``magnitudes`` radians (:class:`worlds.encoders.StepActions`,
per joint ``[+m1, +m2, ..., -m1, -m2, ...]``), then the physics runs ``substeps``
MuJoCo steps of 10 ms.

Observation: five quantities, each scaled to [0, 1] by its range and encoded by the
same ``PopulationCode(0, 1, bins)`` (``bins`` overlapping triangular bins, centres
evenly spaced over the range), concatenated in this order:

====================  =============================================  ===========
quantity              range mapped to [0, 1]                          elements
====================  =============================================  ===========
shoulder angle        [-pi, pi] rad                                   bins
elbow angle           [-160, 160] deg                                 bins
direction x           [-1, 1] (unit vector fingertip -> target)       bins
direction y           [-1, 1]                                         bins
distance              sqrt(distance / 0.46 m), so the bins are        bins
                      densest near the target
====================  =============================================  ===========

Reward, in [-1, 1]: 1 when the fingertip is within ``target_size`` of the target's
centre, else ``shaping * max(0, 1 - (distance - target_size) / 0.24 m)``; minus
``energy_cost * sum(|steps|) / max(magnitudes)``, the cost of the commands issued.

The expert solves the arm's inverse kinematics analytically (on the elbow branch
nearer the current command) and issues the one command that brings the commands
closest to that solution.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import Any

import mujoco
import numpy as np

from worlds import parts, register
from worlds.arm import ArmWorld
from worlds.options import accepts_renamed_options, check_option

# Distance from the shoulder at which targets appear, metres.
TARGET_RADII = (0.05, 0.22)


def scene():
    """The reach scene (:mod:`worlds.parts`): the arm on a checkered floor seen from above, and a green target disc.

    As plain MJCF: ``assets/scenes/reach.xml`` (``scripts/export_scenes.py``).

    The shoulder is 1 cm above the floor at the origin; the camera ``top`` looks down
    from 0.75 m; the target is a mocap body ``target`` with a disc geom ``target``
    (radius 0.04 m, which :class:`Reach` sets to its ``target_size``). No gravity and no
    contacts: the arm only turns.
    """
    root = parts.scene("reach", timestep=0.01, gravity=False, contact=False, headlight=(0.4, 0.6))
    parts.light(root, "top", pos=(0, 0, 1), direction=(0, 0, -1))
    root.worldbody.add("camera", name="top", pos=(0, 0, 0.75), quat=(1, 0, 0, 0), fovy=45)
    checker = parts.material(
        root, "floor", checker=((0.15, 0.2, 0.25), (0.2, 0.25, 0.3)), texrepeat=(6, 6)
    )
    parts.floor(root, half_size=0.3, grid=0.1, material=checker)
    parts.planar_arm(root, height=0.01, base_top=0.02)
    parts.target_marker(
        root, pos=(0.15, 0, 0.01), type="cylinder", size=(0.04, 0.002), rgba=(0.2, 0.8, 0.3, 0.8)
    )
    return root


@register("reach", "two-link planar arm brings its fingertip to a target that jumps on a schedule")
class Reach(ArmWorld):
    """The reach world; see the module docstring for observations, actions and reward.

    Options (validated; the error names the allowed range):
        target_size: radius within which the reward is 1, metres, [0.005, 0.1].
        target_period: steps between target jumps, [0, 1e6]; 0 moves it only at reset.
        shaping: reward scale of the distance shaping outside the target, [0, 1].
        energy_cost: cost of a full-size step, [0, 1].
        magnitudes: step sizes of the commands, 1 to 6 values in [0.001, 1] rad.
        bins: population-code bins per observed quantity, [3, 25].
        substeps: 10 ms physics steps per world step, [1, 50].
        render_size: side of the :meth:`render` frame, pixels, [16, 480].
    """

    name = "reach"
    render_camera = "top"

    @accepts_renamed_options
    def __init__(
        self,
        *,
        target_size: float = 0.04,
        target_period: int = 100,
        shaping: float = 0.5,
        energy_cost: float = 0.1,
        magnitudes: Sequence[float] = (0.05, 0.2),
        bins: int = 7,
        substeps: int = 5,
        render_size: int = 200,
    ) -> None:
        target_size = check_option(self.name, "target_size", target_size, 0.005, 0.1)
        super().__init__(
            target_size=target_size,
            target_period=target_period,
            shaping=shaping,
            energy_cost=energy_cost,
            magnitudes=magnitudes,
            bins=bins,
            substeps=substeps,
            render_size=render_size,
        )
        self.target_size = target_size
        model = self.physics.model
        model.geom_size[mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_GEOM, "target"), 0] = (
            target_size
        )
        self.reach = sum(self.physics.lengths)
        self.max_distance = self.reach + TARGET_RADII[1]
        self.n_observations = 5 * self.bins

    def build_scene(self):
        return scene()

    def _new_target(self) -> None:
        radius = self.rng.uniform(*TARGET_RADII)
        angle = self.rng.uniform(-math.pi, math.pi)
        self.physics.set_target(
            self.physics.origin[:2] + radius * np.array([math.cos(angle), math.sin(angle)])
        )

    def _observe(self) -> np.ndarray:
        offset = self.physics.finger_to_target()
        distance = float(np.hypot(*offset))
        direction = offset / distance if distance > 0 else np.zeros(2)
        fractions = np.concatenate(
            [
                self._joint_fractions(),
                (direction + 1.0) / 2.0,
                [math.sqrt(min(distance / self.max_distance, 1.0))],
            ]
        )
        return self.code.encode(fractions).ravel()

    def distance(self) -> float:
        """Fingertip to target centre, metres."""
        return float(np.hypot(*self.physics.finger_to_target()))

    def _reward(self) -> float:
        return float(self.reward_at(self.distance()))

    def reward_at(self, distance):
        """The reward before the energy cost at fingertip-to-target ``distance`` (metres, a
        number or an array): 1 within ``target_size``, the distance shaping outside it."""
        shaped = self.shaping * np.maximum(0.0, 1.0 - (distance - self.target_size) / self.reach)
        return np.where(distance <= self.target_size, 1.0, shaped)

    def expert_action(self) -> np.ndarray:
        command = self.physics.command()
        elbow_sign = 1.0 if command[1] >= 0 else -1.0
        return self._expert_toward(
            self.physics.inverse_kinematics(self.physics.target(), elbow_sign)
        )

    def state(self) -> dict[str, Any]:
        return {**super().state(), "distance": round(self.distance(), 5)}
