"""Reducing a converted OpenSim model to the planar HAT: which coordinates, named how.

The planar HAT keeps ten coordinates: the pelvis's fore-aft and vertical translations and
tilt, and per side the hip, knee and ankle rotations in the sagittal plane, and the
lumbar extension. Which of a model's coordinates play these roles is read from the
model itself, not from a list of names: the full MJCF (every coordinate a joint) is
compiled and, at the default pose,

* a coordinate is *sagittal* if it is a hinge within 30 deg of the sagittal normal
  (MuJoCo's y: OpenSim's z, the converter rotates the root) or a slide within 30 deg of
  the sagittal plane. Its axis is kept as the model has it: gait2354's ankle axis, for
  one, is inclined 12 deg from the normal (so the foot moves slightly out of the plane, as
  in the 3D model and its inverse kinematics);
* the root body's sagittal slides are ``pelvis_tx`` (the one along MuJoCo x) and
  ``pelvis_ty`` (along z), its sagittal hinge ``pelvis_tilt``;
* of the root's child bodies, those whose subtree holds contact geoms are the legs (right
  where it lies at negative MuJoCo y, OpenSim's +z), the other the trunk; along each leg,
  from the pelvis to the body with the contacts, the first three sagittal hinges are the
  hip, knee and ankle; the trunk's first sagittal hinge is the lumbar extension;
* every other coordinate (out of the plane, or beyond the ankle such as the subtalar
  and toe joints) is locked at 0, its joint removed (the bodies then move rigidly
  together, as a weld).

Signs: the HAT's convention (that of OpenSim's gait10dof18musc, whose sagittal axes are
all OpenSim +z, MuJoCo -y) is a positive rotation about MuJoCo -y and translations along
+x and +z. A model coordinate about +y gets ``sign = -1``: the MJCF joint is written about
-y with the range negated, and a trial's values of that coordinate are multiplied by -1
(:func:`mtg_envs.dynamics.trial_id.in_model_coordinates`, which reads the map from the
MJCF's ``<custom><text name="mtg_envs_coordinate_map">``).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import mujoco
import numpy as np

from .osim import OsimFormatError

#: The planar HAT's coordinates, named once for the envs, the optimal control and the jobs:
#: the pelvis (m, m, rad), the 7 actuated joints in the envs' action order, and the same
#: joints in the order of the thesis' tables (7 and 8 onwards).
PELVIS = ("pelvis_tx", "pelvis_ty", "pelvis_tilt")
JOINTS = ("hip_flexion_r", "knee_angle_r", "ankle_angle_r", "hip_flexion_l", "knee_angle_l",
          "ankle_angle_l", "lumbar_extension")
TABLE_JOINTS = ("lumbar_extension", "hip_flexion_r", "hip_flexion_l", "knee_angle_r",
                "knee_angle_l", "ankle_angle_r", "ankle_angle_l")

MAP_TEXT = "mtg_envs_coordinate_map"

#: A hinge is sagittal within 30 deg of the sagittal normal (cos 30 deg).
SAGITTAL_COS = float(np.cos(np.radians(30.0)))

_Y = np.array([0.0, 1.0, 0.0])


@dataclass
class PlanarPlan:
    """``rename``: source coordinate -> (HAT name, sign); ``locked``: source -> reason."""

    rename: dict = field(default_factory=dict)
    locked: dict = field(default_factory=dict)

    @property
    def is_identity(self) -> bool:
        return not self.locked and all(src == name and sign == 1 for src, (name, sign)
                                       in self.rename.items())

    def describe(self) -> list[str]:
        lines = [f"{src} -> {name}" + (" (sign -1)" if sign < 0 else "")
                 for src, (name, sign) in self.rename.items() if src != name or sign < 0]
        if self.locked:
            lines.append("locked at 0: " + ", ".join(f"{k} ({v})" for k, v in
                                                     self.locked.items()))
            lines.append("the bodies a locked coordinate moved are welded to their parent: "
                         "MuJoCo lumps their mass and inertia into it (e.g. arms into the "
                         "torso, held at 0; their swing is not in the dynamics)")
        return lines


def _subtree(model, body):
    out, stack = [], [body]
    while stack:
        b = stack.pop()
        out.append(b)
        stack += [c for c in range(model.nbody) if model.body_parentid[c] == b and c != b]
    return out


def _has_contacts(model, bodies):
    return any(model.geom_contype[g] != 0 and model.geom_bodyid[g] in bodies
               for g in range(model.ngeom))


def plan_planar(mjcf_text: str, path: str = "") -> PlanarPlan:
    """The reduction of a full MJCF (see the module docstring)."""
    model = mujoco.MjModel.from_xml_string(mjcf_text)
    data = mujoco.MjData(model)
    mujoco.mj_kinematics(model, data)
    plan = PlanarPlan()
    name = [model.joint(j).name for j in range(model.njnt)]
    axis = data.xaxis
    hinge = [int(model.jnt_type[j]) == int(mujoco.mjtJoint.mjJNT_HINGE) for j in range(model.njnt)]

    def sagittal(j):
        along_y = abs(float(axis[j] @ _Y))
        return along_y > SAGITTAL_COS if hinge[j] else along_y < np.sqrt(1 - SAGITTAL_COS ** 2)

    def joints_of(body):
        return [j for j in range(model.njnt) if model.jnt_bodyid[j] == body]

    def take(j, hat_name, sign):
        plan.rename[name[j]] = (hat_name, int(sign))

    root = int(model.jnt_bodyid[0])
    for j in joints_of(root):
        if not sagittal(j):
            continue
        if hinge[j]:
            take(j, "pelvis_tilt", -np.sign(axis[j] @ _Y))
        elif abs(axis[j][0]) > abs(axis[j][2]):
            take(j, "pelvis_tx", np.sign(axis[j][0]))
        else:
            take(j, "pelvis_ty", np.sign(axis[j][2]))
    children = [b for b in range(1, model.nbody) if model.body_parentid[b] == root]
    legs = [b for b in children if _has_contacts(model, _subtree(model, b))]
    trunks = [b for b in children if b not in legs]
    if len(legs) != 2:
        raise OsimFormatError(f"{path}: expected two legs (child bodies of the pelvis with "
                              f"feet) for the planar HAT, found {len(legs)}")
    for leg in legs:
        side = "r" if data.xpos[leg][1] < 0 else "l"
        chain, b = [], leg
        while True:  # down the leg, towards the body that holds the contacts
            chain.append(b)
            own = [g for g in range(model.ngeom) if model.geom_bodyid[g] == b
                   and model.geom_contype[g] != 0]
            if own:
                break
            nxt = [c for c in range(model.nbody) if model.body_parentid[c] == b
                   and _has_contacts(model, _subtree(model, c))]
            if not nxt:
                break
            b = nxt[0]
        sagittal_hinges = [j for body in chain for j in joints_of(body)
                           if hinge[j] and sagittal(j)]
        for j, role in zip(sagittal_hinges, ("hip_flexion", "knee_angle", "ankle_angle")):
            take(j, f"{role}_{side}", -np.sign(axis[j] @ _Y))
    for trunk in trunks[:1]:
        sag = [j for j in joints_of(trunk) if hinge[j] and sagittal(j)]
        if sag:
            take(sag[0], "lumbar_extension", -np.sign(axis[sag[0]] @ _Y))
    for j in range(model.njnt):
        if name[j] not in plan.rename:
            plan.locked[name[j]] = "in the sagittal plane, beyond the HAT's joints" \
                if sagittal(j) else "out of the sagittal plane"
    hat = {"pelvis_tx", "pelvis_ty", "pelvis_tilt", "lumbar_extension"} | {
        f"{r}_{s}" for r in ("hip_flexion", "knee_angle", "ankle_angle") for s in "rl"}
    missing = hat - {v[0] for v in plan.rename.values()}
    if missing - {"lumbar_extension"}:
        raise OsimFormatError(f"{path}: no coordinate found for {sorted(missing)} of the "
                              "planar HAT (sagittal hinges along each leg, pelvis slides)")
    return plan


def coordinate_map(model: mujoco.MjModel) -> dict:
    """``{model joint: (trial coordinate, sign)}`` from the MJCF's map (identity if none)."""
    out = {model.joint(j).name: (model.joint(j).name, 1) for j in range(model.njnt)}
    tid = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_TEXT, MAP_TEXT)
    if tid < 0:
        return out
    adr, size = model.text_adr[tid], model.text_size[tid]
    text = bytes(model.text_data[adr:adr + size - 1]).decode()
    for item in text.split():
        hat_name, _, rest = item.partition("=")
        src, _, sign = rest.rpartition(":")
        if hat_name in out:
            out[hat_name] = (src, int(sign))
    return out
