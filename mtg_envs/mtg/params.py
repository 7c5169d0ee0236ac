"""MTG parameter tables: the single source of every MTG number in the library.

The numbers live in JSON files, one table each, with their units and provenance:
``mtg_envs/mtg/tables/hat2d.json`` (thesis Table 3) and ``pendulum.json``.
:func:`load_table` reads them (or any such file of a user's, e.g. fitted parameters),
:func:`save_table` writes them; the environments (``mtg_params=``), the actuation and
the OCP (``track(..., mtg_params=)``) take a table, a bundled name or a path. This module
holds the dataclasses, the reading and writing, and the reasoning behind the numbers.

A joint carries one flexor and one extensor MTG. Each table entry says how the
joint's anatomical flexion angle ``theta`` follows from its model coordinate ``q``
(``theta = flexion_sign * q``), so the curves below are always written in flexion
angles while the MJCF keeps OpenSim's coordinate conventions:

=================  ============================  =============
coordinate          positive direction (OpenSim)  flexion_sign
=================  ============================  =============
lumbar_extension    trunk extension               -1
hip_flexion_*       hip flexion                   +1
knee_angle_*        knee extension (flexion < 0)  -1
ankle_angle_*       dorsiflexion                  +1
pendulum ``q``      counter-clockwise swing       +1
=================  ============================  =============

The ankle's "flexor" is the dorsiflexor, its "extensor" the plantarflexor, as in
the thesis' Table 3 (extension 127.6 N m > flexion 44.3 N m).
"""

from __future__ import annotations

import json
import os
from dataclasses import dataclass, field

import numpy as np

FLEXOR = +1
EXTENSOR = -1


@dataclass(frozen=True)
class MTGParams:
    """One muscle torque generator.

    Attributes:
        tau0: maximum isometric torque tau_o^M, N m (> 0).
        qdot_max: maximum shortening angular velocity, rad/s (> 0).
        h, k, p: torque-angle parabola (eq. 3): vertex ``(h, k)`` in flexion angle
            theta (rad, dimensionless), concavity ``p`` (rad^2, < 0).
        l0: slack angle of the passive element in this MTG's own stretch angle
            ``phi = -d * theta`` (the extensor's is the flexion angle, the flexor's the
            extension angle), rad; ``None`` if the MTG has no passive element.
        kpe, eps0: passive curve shape factor and strain (eq. 8), dimensionless, rad.
        beta_pe: normalised passive damping (eq. 6), dimensionless.
    """

    tau0: float
    qdot_max: float
    h: float
    k: float
    p: float
    l0: float | None = None
    kpe: float = 3.0
    eps0: float = 0.5
    beta_pe: float = 0.1

    def __post_init__(self):
        if not (self.tau0 > 0 and self.qdot_max > 0):
            raise ValueError(f"tau0 and qdot_max must be positive, got {self}")
        if not (self.p < 0 and self.k > 0):
            raise ValueError(f"fA must be a concave parabola (p < 0, k > 0), got {self}")


@dataclass(frozen=True)
class JointMTGs:
    """The flexor/extensor pair of one joint and its joint damping (eqs. 5, 7).

    Attributes:
        joint: name of the joint (and its coordinate) in the MJCF / OpenSim model.
        flexion_sign: +1 or -1, ``theta = flexion_sign * q``.
        flexor, extensor: the two MTGs.
        eta: normalised joint damping scale factor (eq. 7): 0.2 for lower-body joints.
    """

    joint: str
    flexion_sign: int
    flexor: MTGParams
    extensor: MTGParams
    eta: float = 0.2

    def __post_init__(self):
        if self.flexion_sign not in (-1, 1):
            raise ValueError(f"{self.joint}: flexion_sign must be +1 or -1")

    @property
    def damping(self) -> float:
        """Joint damping coefficient beta of eq. 7, N m s/rad."""
        return self.eta * (self.flexor.tau0 + self.extensor.tau0) / (
            self.flexor.qdot_max + self.extensor.qdot_max)


@dataclass(frozen=True)
class MTGSet:
    """All MTG pairs of a model, plus activation time constants (s)."""

    name: str
    joints: tuple[JointMTGs, ...]
    source: str
    tau_act: float = 0.015
    tau_deact: float = 0.060
    _index: dict = field(init=False, repr=False, compare=False)

    def __post_init__(self):
        object.__setattr__(self, "_index", {j.joint: j for j in self.joints})
        if len(self._index) != len(self.joints):
            raise ValueError(f"{self.name}: duplicate joint names")

    def __getitem__(self, joint: str) -> JointMTGs:
        try:
            return self._index[joint]
        except KeyError:
            raise KeyError(f"{self.name} has no MTGs for joint {joint!r}; "
                           f"known joints: {sorted(self._index)}") from None

    @property
    def joint_names(self) -> tuple[str, ...]:
        return tuple(j.joint for j in self.joints)

    @property
    def mtg_names(self) -> tuple[str, ...]:
        """Actuator names, flexor then extensor per joint: ``<joint>_flexor``, ..."""
        return tuple(f"{j.joint}_{kind}" for j in self.joints for kind in ("flexor", "extensor"))

    @property
    def has_passive(self) -> bool:
        return any(m.l0 is not None for j in self.joints for m in (j.flexor, j.extensor))

    def arrays(self) -> "MTGArrays":
        return MTGArrays.from_set(self)


@dataclass(frozen=True, eq=False)
class MTGArrays:
    """An :class:`MTGSet` flattened into per-MTG numpy arrays (flexor, extensor, ...).

    ``joint_of[i]`` is the joint index of MTG ``i``; ``direction`` is +1 (flexor) or
    -1 (extensor); ``has_pe`` is 1.0 where the MTG has a passive element (``l0`` is
    then meaningful) and 0.0 elsewhere. ``damping`` holds one beta per joint.
    """

    direction: np.ndarray
    flexion_sign: np.ndarray
    joint_of: np.ndarray
    tau0: np.ndarray
    qdot_max: np.ndarray
    h: np.ndarray
    k: np.ndarray
    p: np.ndarray
    has_pe: np.ndarray
    l0: np.ndarray
    kpe: np.ndarray
    eps0: np.ndarray
    beta_pe: np.ndarray
    damping: np.ndarray

    #: Derived per-MTG constants (set in __post_init__): ``-direction / qdot_max``
    #: maps flexion velocity to normalised lengthening velocity, ``flexion_sign *
    #: direction * tau0`` maps per-unit MTG torque to N m about the model coordinate.
    lengthening_gain: np.ndarray = field(init=False, repr=False)
    torque_scale: np.ndarray = field(init=False, repr=False)

    def __post_init__(self):
        object.__setattr__(self, "lengthening_gain", -self.direction / self.qdot_max)
        object.__setattr__(self, "torque_scale", self.flexion_sign * self.direction * self.tau0)

    @classmethod
    def from_set(cls, mtgs: MTGSet) -> "MTGArrays":
        rows = [(ji, j, d, m) for ji, j in enumerate(mtgs.joints)
                for d, m in ((FLEXOR, j.flexor), (EXTENSOR, j.extensor))]

        def col(f):
            return np.array([f(*r) for r in rows], dtype=float)

        return cls(
            direction=col(lambda ji, j, d, m: d),
            flexion_sign=col(lambda ji, j, d, m: j.flexion_sign),
            joint_of=np.array([r[0] for r in rows], dtype=int),
            tau0=col(lambda ji, j, d, m: m.tau0),
            qdot_max=col(lambda ji, j, d, m: m.qdot_max),
            h=col(lambda ji, j, d, m: m.h),
            k=col(lambda ji, j, d, m: m.k),
            p=col(lambda ji, j, d, m: m.p),
            has_pe=col(lambda ji, j, d, m: m.l0 is not None),
            l0=col(lambda ji, j, d, m: 0.0 if m.l0 is None else m.l0),
            kpe=col(lambda ji, j, d, m: m.kpe),
            eps0=col(lambda ji, j, d, m: m.eps0),
            beta_pe=col(lambda ji, j, d, m: m.beta_pe),
            damping=np.array([j.damping for j in mtgs.joints], dtype=float),
        )


# --------------------------------------------------------------------------------------
# The tables themselves are files, mtg_envs/mtg/tables/<name>.json (loaded at the end of
# this module); what their numbers are and the choices behind them:
#
# Pendulum (thesis section 3.1.1): tau0 = 10 N m for both MTGs, h = -0.02 rad, k = 1,
# p = -0.57 rad^2, no passive element, no joint damping.
# The thesis gives no qdot_max for the pendulum (its eq. 4 is applied to qdot directly,
# i.e. qdot_max = 1 rad/s, which would cancel all active torque above 1 rad/s while the
# bob swings at up to ~6.3 rad/s). We use 10 rad/s: above the fastest free swing of a
# 0.5 m pendulum dropped from 90 deg (sqrt(2 g / l) = 6.26 rad/s) and of the order of
# the lower-limb values of Table 3 (8-22 rad/s).
#
# 2D HAT (thesis Table 3): tau0 from Millard et al. 2017, qdot_max from Jackson (MI),
# beta_PE from Anderson 2007, eta from Millard 2017; fA and fPE parameters per joint.
# Table 3 gives one (h, k, p) per joint, used for both MTGs as the thesis did; h is a
# flexion angle (knee h = 1.042 rad = 60 deg of flexion, where knee extensors peak).
# Table 3 gives one slack angle l0 per joint. It lies on the flexed side of every
# joint's walking range (hip 0.70, knee 1.40 rad of flexion) or at neutral (ankle
# -0.10 rad), where the *extensors* (hip extensors, quadriceps, triceps surae, back
# extensors) are stretched, so it is the extensor's slack angle. The thesis gives none
# for the flexors; applying the same l0 to them would make them pull with hundreds of
# N m across all of gait. Flexors therefore carry no passive element (l0 null).


# --------------------------------------------------------------------------------------
# Parameter-table files (JSON): one MTGSet per file, with units and provenance.
TABLE_DIR = os.path.join(os.path.dirname(__file__), "tables")

#: Units of every number of a table file.
UNITS = {"tau0": "N m", "qdot_max": "rad/s", "h": "rad (flexion angle)", "k": "1",
         "p": "rad^2", "l0": "rad (the MTG's stretch angle), null: no passive element",
         "kpe": "1", "eps0": "rad", "beta_pe": "1", "eta": "1", "flexion_sign": "+1/-1",
         "tau_act": "s", "tau_deact": "s"}

_MTG_FIELDS = ("tau0", "qdot_max", "h", "k", "p", "l0", "kpe", "eps0", "beta_pe")


def table_to_dict(mtgs: MTGSet, provenance: dict | None = None) -> dict:
    """The JSON document of a parameter table (see :func:`load_table`)."""
    return {"name": mtgs.name, "source": mtgs.source, "units": UNITS,
            "provenance": provenance or {}, "tau_act": mtgs.tau_act,
            "tau_deact": mtgs.tau_deact,
            "joints": [{"joint": j.joint, "flexion_sign": j.flexion_sign, "eta": j.eta,
                        **{kind: {f: getattr(getattr(j, kind), f) for f in _MTG_FIELDS}
                           for kind in ("flexor", "extensor")}} for j in mtgs.joints]}


def table_from_dict(doc: dict, where: str = "table") -> MTGSet:
    """An MTGSet from a table document; errors name the entry."""
    try:
        joints = []
        for k, j in enumerate(doc["joints"]):
            pair = {}
            for kind in ("flexor", "extensor"):
                m = j[kind]
                unknown = set(m) - set(_MTG_FIELDS)
                if unknown:
                    raise ValueError(f"joints[{k}].{kind}: unknown field(s) {sorted(unknown)}")
                pair[kind] = MTGParams(**m)
            joints.append(JointMTGs(j["joint"], int(j["flexion_sign"]), pair["flexor"],
                                    pair["extensor"], eta=float(j.get("eta", 0.2))))
        return MTGSet(name=doc["name"], joints=tuple(joints), source=doc.get("source", ""),
                      tau_act=float(doc.get("tau_act", 0.015)),
                      tau_deact=float(doc.get("tau_deact", 0.060)))
    except (KeyError, TypeError, ValueError) as e:
        raise ValueError(f"{where}: not a valid MTG parameter table ({type(e).__name__}: "
                         f"{e})") from None


def resolve_json(name_or_path, folder: str, what: str) -> str:
    """The path of a JSON file given as a path or as the name of one in ``folder``."""
    path = os.fspath(name_or_path)
    if os.path.isfile(path):
        return path
    bundled = os.path.join(folder, f"{path}.json")
    if not os.path.isfile(bundled):
        names = sorted(f[:-5] for f in os.listdir(folder) if f.endswith(".json"))
        raise FileNotFoundError(f"{what} {path!r} is neither a file nor one of the bundled "
                                f"{names}")
    return bundled


def load_table(table) -> MTGSet:
    """An MTGSet from an MTGSet (returned as is), a bundled table's name (``"hat2d"``,
    ``"pendulum"``, ``mtg_envs/mtg/tables/<name>.json``) or a JSON file's path."""
    if isinstance(table, MTGSet):
        return table
    if not isinstance(table, (str, os.PathLike)):
        raise TypeError(f"an MTG table is an MTGSet, a bundled name or a path, got "
                        f"{type(table).__name__}")
    path = resolve_json(table, TABLE_DIR, "MTG table")
    try:
        with open(path) as f:
            doc = json.load(f)
    except json.JSONDecodeError as e:
        raise ValueError(f"{path}: not valid JSON ({e})") from None
    return table_from_dict(doc, path)


def save_table(mtgs: MTGSet, path, provenance: dict | None = None) -> str:
    """Write a parameter table file (JSON, with units and provenance); returns the path."""
    with open(path, "w") as f:
        json.dump(table_to_dict(mtgs, provenance), f, indent=1)
        f.write("\n")
    return str(path)


HAT2D = load_table("hat2d")
PENDULUM = load_table("pendulum")
#: The pendulum's assumed maximum velocity, rad/s (see above; in tables/pendulum.json).
PENDULUM_QDOT_MAX = PENDULUM["hinge"].flexor.qdot_max
PARAMETER_SETS = {s.name: s for s in (PENDULUM, HAT2D)}
