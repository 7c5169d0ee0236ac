"""Body-size scaling of an MTG table from one subject's model to another's.

Dynamic similarity (Hof 1996, "Scaling gait data to body size", Gait & Posture 4:222-223):
with body mass ``m``, leg length ``l`` and gravity ``g``, a joint moment scales with
``m g l`` and an angular velocity with ``sqrt(g / l)``. Applied to a table fitted on
subject A and used on subject B::

    tau0_B     = tau0_A * (m_B l_B) / (m_A l_A)
    qdot_max_B = qdot_max_A * sqrt(l_A / l_B)

Angles (``h``, ``p``, ``l0``, ``eps0``) and the dimensionless factors (``k``, ``kpe``,
``beta_pe``, ``eta``) are kept; the joint damping of eq. 7 (``eta * sum tau0 / sum
qdot_max``) follows from the scaled values; the activation time constants are kept.
The leg length is the hip-to-ankle distance of the model's right leg at the reference
pose (femur plus tibia: the ``tibia_r`` and ``talus_r`` bodies' offsets in the MJCF),
the mass the model's total mass.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass

import mujoco
import numpy as np

from .params import MTGSet


@dataclass(frozen=True)
class BodySize:
    """A subject's size for scaling: ``mass`` kg, ``leg_length`` m (hip to ankle)."""

    mass: float
    leg_length: float

    def __post_init__(self):
        for name in ("mass", "leg_length"):
            v = getattr(self, name)
            if not (np.isfinite(v) and v > 0):
                raise ValueError(f"{name} must be a positive number, got {v}")

    @classmethod
    def of_model(cls, model: mujoco.MjModel, thigh="tibia_r", shank="talus_r") -> "BodySize":
        """Total mass and the leg's length (``thigh`` and ``shank`` bodies' offsets)."""
        try:
            leg = sum(float(np.linalg.norm(model.body(b).pos)) for b in (thigh, shank))
        except KeyError:
            raise ValueError(f"the model has no bodies {thigh!r} and {shank!r} to measure "
                             "its leg length (a gait10dof18musc-family HAT model has)") from None
        return cls(float(model.body_subtreemass[0]), leg)


def similarity_factors(source: BodySize, target: BodySize) -> tuple[float, float]:
    """``(torque, angular velocity)`` factors from ``source``'s body to ``target``'s:
    ``m_B l_B / (m_A l_A)`` and ``sqrt(l_A / l_B)`` (above)."""
    torque = (target.mass * target.leg_length) / (source.mass * source.leg_length)
    return torque, float(np.sqrt(source.leg_length / target.leg_length))


def scale_to_body(table: MTGSet, source: BodySize, target: BodySize,
                  name: str | None = None) -> MTGSet:
    """``table`` (fitted on a subject of size ``source``) scaled to ``target`` (above)."""
    torque, speed = similarity_factors(source, target)

    def mtg(p):
        return dataclasses.replace(p, tau0=p.tau0 * torque, qdot_max=p.qdot_max * speed)

    joints = tuple(dataclasses.replace(j, flexor=mtg(j.flexor), extensor=mtg(j.extensor))
                   for j in table.joints)
    return dataclasses.replace(
        table, name=name or f"{table.name}-scaled", joints=joints,
        source=(f"{table.source}; scaled to another body (Hof 1996): tau0 x {torque:.4f} "
                f"(m l: {source.mass:.2f} kg {source.leg_length:.3f} m -> {target.mass:.2f} "
                f"kg {target.leg_length:.3f} m), qdot_max x {speed:.4f}"))
