"""Convert a planar gait10dof18musc-family ``.osim`` model into MJCF.

What is kept: every body with its mass, centre of mass and inertia; every joint's
parent/child offset frames; coordinates (named as in OpenSim), rotations with their ranges
as joint limits, translations unlimited (OpenSim does not clamp them; a walking model
travels beyond their ranges).

* ``PinJoint`` -> hinge about the joint frames' z axis; ``PlanarJoint`` -> slides along
  its x and y and a hinge about z; ``WeldJoint`` -> a child body without joints (so
  ``calcn_*`` keeps its name for the GRF, the toes are welded).
* The ground-pelvis ``CustomJoint`` (identity functions of tx, ty, tilt and constants)
  -> two slides and a hinge, translations first, as OpenSim's SpatialTransform applies.
* The knee ``CustomJoint`` (rotation about z with spline-coupled translations) -> a
  hinge about a *fixed* axis through the least-squares centre of the tibia's motion over
  ``knee_fit_range`` (as OpenSim Moco's 2D_gait.osim approximates it): the point ``c``
  (femur frame) and ``c_t`` (tibia frame) minimising
  ``sum |p(q) + R(q) c_t - c|^2`` over the range. The RMS of the residual (about 1 mm
  for subject01 over walking's knee range) is written into the MJCF as a comment.

Frames: all bodies keep OpenSim's body frames; the root body is rotated by +90 deg about
x so that OpenSim's y (up) becomes MuJoCo's z and OpenSim's z (right) MuJoCo's -y.
Joint axes are then MuJoCo's -y, and all coordinate signs are OpenSim's.

Contact: a heel and a toe sphere per foot, each a geom (MuJoCo's own contact) and a
site of the same name with four actuators (the smooth contact law of
:mod:`mtg_envs.contact`, whose parameters go into ``<custom>``). Visual geoms are
capsules between joint centres.
"""

from __future__ import annotations

import os
from dataclasses import dataclass

import numpy as np

from ..contact.actuation import FRAME_SITE
from .osim import Joint, OsimFormatError, OsimModel, read_osim

#: OpenSim (y up) -> MuJoCo (z up): +90 deg about x.
R_WORLD = np.array([[1.0, 0.0, 0.0], [0.0, 0.0, -1.0], [0.0, 1.0, 0.0]])

#: Knee range of walking over which the fixed knee axis is fitted, rad
#: (subject01's knee_angle spans about -1.2 to 0 rad in gait).
KNEE_FIT_RANGE = (-1.25, 0.05)


@dataclass(frozen=True)
class ContactSphere:
    """A foot sphere: ``pos`` (m, body frame, OpenSim axes) is the smooth contact law's
    sphere (a sphere site); ``geom_pos`` that of the geom MuJoCo's own contact uses
    (default ``pos``)."""

    body: str
    pos: tuple
    radius: float
    name: str
    geom_pos: tuple | None = None


def default_contacts(side):
    """Heel and toe spheres of one foot (``side`` is ``"r"`` or ``"l"``).

    Placed in the calcn_/toes_ frames of gait10dof18musc for the smooth contact law
    (:mod:`mtg_envs.contact`), which needs about 12 mm of indentation to carry body
    weight: the heights (heel 12 mm, toe 14 mm below where their lowest points touch
    the floor in subject01's loaded stance) minimise the vertical GRF error of the law
    at subject01's IK kinematics over its right gait cycle (a grid search of 2 mm steps;
    25 % body weight RMS there, which the tracking then brings down by moving).
    The geoms of MuJoCo's own (stiffer) contact keep the earlier placement, whose lowest
    points lie within about 2 mm of the floor in loaded stance (``contact="mujoco"``).
    """
    return (ContactSphere(f"calcn_{side}", (0.02, -0.027, 0.0), 0.03, f"heel_{side}",
                          (0.02, -0.015, 0.0)),
            ContactSphere(f"toes_{side}", (0.05, -0.034, 0.0), 0.02, f"toe_{side}",
                          (0.05, -0.02, 0.0)))


def _quat(R):
    """Unit quaternion (w, x, y, z) of a rotation matrix."""
    w = np.sqrt(max(0.0, 1 + R[0, 0] + R[1, 1] + R[2, 2])) / 2
    x = np.sqrt(max(0.0, 1 + R[0, 0] - R[1, 1] - R[2, 2])) / 2
    y = np.sqrt(max(0.0, 1 - R[0, 0] + R[1, 1] - R[2, 2])) / 2
    z = np.sqrt(max(0.0, 1 - R[0, 0] - R[1, 1] + R[2, 2])) / 2
    x = np.copysign(x, R[2, 1] - R[1, 2])
    y = np.copysign(y, R[0, 2] - R[2, 0])
    z = np.copysign(z, R[1, 0] - R[0, 1])
    return np.array([w, x, y, z])


def _v(x):
    return " ".join(f"{float(a):.10g}" for a in x)


def _rot_z(q):
    c, s = np.cos(q), np.sin(q)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


def fit_fixed_axis(joint: Joint, fit_range=KNEE_FIT_RANGE, n=200):
    """Least-squares fixed rotation centre of a coupled CustomJoint (rotation about z).

    ``fit_range`` is ``(low, high)`` (``n`` evenly spaced angles) or the angles themselves
    (e.g. the knee angles of a trial, weighting the fit as the motion visits them).

    Returns ``(coordinate, c, c_t, rms)``: the coordinate, the centre in the parent
    offset frame, the same point in the child offset frame (m) and the RMS residual (m).
    """
    rot = [a for a in joint.transform if a.name.startswith("rotation") and a.coordinate]
    if len(rot) != 1 or not rot[0].function.is_identity or not (
            np.allclose(rot[0].axis, [0, 0, 1]) or np.allclose(rot[0].axis, [0, 0, -1])):
        raise OsimFormatError(f"joint {joint.name!r}: a coupled CustomJoint needs exactly one "
                              "rotation, about +z or -z, equal to its coordinate")
    coord = rot[0].coordinate
    sign = 1.0 if rot[0].axis[2] > 0 else -1.0  # -z: the coordinate counts the other way
    q = np.linspace(*fit_range, n) if len(fit_range) == 2 else np.asarray(fit_range, float)
    q = sign * q  # the fit range is in gait10dof18musc's convention (flexion negative)
    n = len(q)
    p = np.zeros((n, 3))
    for ax in joint.transform:
        if ax.name.startswith("translation"):
            p += np.outer(ax.function(q), ax.axis / np.linalg.norm(ax.axis))
    # unknowns (c_t x, c_t y, c x, c y):  R(q) c_t - c = -p(q)
    A = np.zeros((2 * n, 4))
    b = np.zeros(2 * n)
    for i, qi in enumerate(q):
        R = _rot_z(sign * qi)[:2, :2]
        A[2 * i:2 * i + 2, :2] = R
        A[2 * i:2 * i + 2, 2:] = -np.eye(2)
        b[2 * i:2 * i + 2] = -p[i, :2]
    sol, *_ = np.linalg.lstsq(A, b, rcond=None)
    resid = A @ sol - b
    rms = float(np.sqrt(np.mean(resid.reshape(n, 2) ** 2) * 2))
    z = float(np.mean(p[:, 2]))
    c = np.array([sol[2], sol[3], z])
    c_t = np.array([sol[0], sol[1], 0.0])
    return coord, c, c_t, rms


class _Writer:
    def __init__(self, model: OsimModel, knee_fit_range, contacts, plan=None):
        self.m = model
        self.fit_range = knee_fit_range
        self.contacts = contacts
        self.plan = plan  # PlanarPlan: renames, signs, locked coordinates
        self.children = {}
        for j in model.joints:
            self.children.setdefault(j.parent.body, []).append(j)
        self.notes = []
        self.coordinates = []
        self.balance_inertia = False

    def joint_xml(self, joint: Joint, indent, record=True):
        """Placement of the child body (pos, R in parent body) and its joint elements.

        With ``record`` the joint's coordinates and fit notes are recorded (once per joint).
        """
        Rp, tp = joint.parent.rotation, joint.parent.translation
        Rc, tc = joint.child.rotation, joint.child.translation
        R = Rp @ Rc.T
        d = np.zeros(3)
        joints = []
        pad = " " * indent
        rng = {c.name: c.range for c in joint.coordinates}

        def mapped(name):
            """(written name, sign), or None for a locked coordinate."""
            if self.plan is None:
                return name, 1
            if name in self.plan.locked:
                return None
            return self.plan.rename.get(name, (name, 1))

        def hinge(name, axis_c, pos_c):
            m = mapped(name)
            if m is None:
                return
            out, sign = m
            lo, hi = sorted((sign * rng[name][0], sign * rng[name][1]))
            if record:
                self.coordinates.append(out)
            joints.append(f'{pad}<joint name="{out}" type="hinge" axis="{_v(sign * axis_c)}" '
                          f'pos="{_v(pos_c)}" range="{lo:.8g} {hi:.8g}"/>')

        def slide(name, axis_c):
            # Translations are left unlimited: OpenSim does not clamp them (gait models'
            # pelvis_tx/ty have clamped=false) and a model walking on MuJoCo's floor goes
            # further than their ranges (subject01's +-5 m lasted 3.7 s of belt-frame
            # walking, and ended every episode there).
            m = mapped(name)
            if m is None:
                return
            out, sign = m
            if record:
                self.coordinates.append(out)
            joints.append(f'{pad}<joint name="{out}" type="slide" axis="{_v(sign * axis_c)}"/>')

        if joint.kind == "WeldJoint":
            pass
        elif joint.kind == "PlanarJoint":
            # coordinates rz, tx, ty: translations in the joint frame's x-y plane, then the
            # rotation about its z (as SimTK's Planar mobilizer)
            rz, tx, ty = joint.coordinates
            slide(tx.name, Rc @ np.array([1.0, 0.0, 0.0]))
            slide(ty.name, Rc @ np.array([0.0, 1.0, 0.0]))
            hinge(rz.name, Rc @ np.array([0.0, 0.0, 1.0]), tc)
        elif joint.kind == "PinJoint":
            (coord,) = joint.coordinates
            hinge(coord.name, Rc @ np.array([0.0, 0.0, 1.0]), tc)
        elif joint.kind == "CustomJoint":
            coupled = any(a.name.startswith("translation") and a.coordinate and
                          not a.function.is_identity for a in joint.transform)
            if coupled:
                coord, c, c_t, rms = fit_fixed_axis(joint, self.fit_range)
                d = c - c_t
                rot_axis = next(a.axis for a in joint.transform
                                if a.name.startswith("rotation") and a.coordinate)
                hinge(coord, Rc @ np.array([0.0, 0.0, np.sign(rot_axis[2])]), tc + Rc @ c_t)
                if record:
                    own = np.sign(rot_axis[2]) * np.asarray(self.fit_range, float)
                    lo, hi = float(own.min()), float(own.max())  # in the coordinate's values
                    self.notes.append(f"{joint.name}: fixed axis at {_v(c)} (parent frame), "
                                      f"fitted over {coord} in [{lo:.4g}, {hi:.4g}] rad, "
                                      f"RMS residual {rms * 1000:.2f} mm")
            else:
                trans = [a for a in joint.transform if a.name.startswith("translation")]
                rots = [a for a in joint.transform if a.name.startswith("rotation")]
                for a in trans + rots:
                    if a.coordinate is None:
                        if a.function.constant is None:
                            raise OsimFormatError(f"{joint.name}: {a.name} has no coordinate "
                                                  "and is not constant")
                        if a.name.startswith("rotation") and a.function.constant != 0:
                            raise OsimFormatError(f"{joint.name}: constant rotations are not "
                                                  "supported")
                        if a.name.startswith("translation"):
                            d = d + a.function.constant * a.axis
                    elif not a.function.is_identity:
                        raise OsimFormatError(f"{joint.name}: {a.name} is not the identity of "
                                              f"{a.coordinate}; unsupported")
                for a in trans:
                    if a.coordinate:
                        slide(a.coordinate, Rc @ a.axis)
                for a in rots:
                    if a.coordinate:
                        hinge(a.coordinate, Rc @ a.axis, tc)
        else:
            raise OsimFormatError(f"joint {joint.name!r}: unsupported joint type {joint.kind}")
        pos = tp + Rp @ d - R @ tc
        return pos, R, joints

    def body_xml(self, joint: Joint, indent, root=False):
        b = self.m.bodies.get(joint.child.body)
        if b is None:
            raise OsimFormatError(f"joint {joint.name!r}: unknown child body {joint.child.body!r}")
        pos, R, joints = self.joint_xml(joint, indent + 2)
        if root:
            pos, R = R_WORLD @ pos, R_WORLD @ R
        pad = " " * indent
        lines = [f'{pad}<body name="{b.name}" pos="{_v(pos)}" quat="{_v(_quat(R))}">']
        if root:
            lines.append(f'{pad}  <camera name="track" mode="trackcom" pos="0 -0.2 3.2" '
                         'xyaxes="1 0 0 0 1 0"/>')
        lines += joints
        self.check_inertia(b)
        lines.append(f'{pad}  <inertial pos="{_v(b.com)}" mass="{b.mass:.10g}" '
                     f'fullinertia="{_v(b.inertia)}"/>')
        lines += self.geoms(b.name, indent + 2)
        for child in self.children.get(b.name, []):
            lines += self.body_xml(child, indent + 2)
        lines.append(f"{pad}</body>")
        return lines

    def check_inertia(self, b):
        """Principal moments must satisfy A + B >= C. Inertias written rounded in a
        .osim can miss it by a hair: within 1 % of C MuJoCo's ``balanceinertia`` is
        switched on (and noted); beyond, the model is refused."""
        xx, yy, zz, xy, xz, yz = b.inertia
        eig = np.sort(np.linalg.eigvalsh(np.array([[xx, xy, xz], [xy, yy, yz],
                                                    [xz, yz, zz]])))
        short = eig[2] - eig[0] - eig[1]
        if short > 1e-12 * max(eig[2], 1e-12):
            if short > 0.01 * eig[2]:
                raise OsimFormatError(f"body {b.name!r}: its inertia's principal moments "
                                      f"{eig} violate A + B >= C by {short:.3g} kg m^2 "
                                      "(more than 1 %): not a physical inertia")
            self.balance_inertia = True
            self.notes.append(f"{b.name}: inertia short of A + B >= C by {short:.3g} kg m^2 "
                              "(rounding in the .osim): MuJoCo's balanceinertia is on")

    def geoms(self, body, indent):
        pad = " " * indent
        out = []
        for child in self.children.get(body, []):
            pos, _, _ = self.joint_xml(child, 0, record=False)
            if np.linalg.norm(pos) > 0.02:
                out.append(f'{pad}<geom class="bone" type="capsule" fromto="0 0 0 {_v(pos)}"/>')
        b = self.m.bodies[body]
        if body == "torso":
            out.append(f'{pad}<geom class="bone" type="capsule" size="0.07" '
                       f'fromto="0 0 0 {_v(2 * b.com)}"/>')
            out.append(f'{pad}<geom class="bone" type="sphere" size="0.1" pos="{_v(2.1 * b.com)}"/>')
        if body.startswith("toes") or (body.startswith("calcn") and not self.children.get(body)):
            out.append(f'{pad}<geom class="bone" type="capsule" size="0.02" '
                       f'fromto="0 0 0 {_v(2 * b.com)}"/>')
        for s in self.contacts:
            if s.body == body:
                out.append(f'{pad}<geom name="{s.name}" class="contact" type="sphere" '
                           f'size="{s.radius}" pos="{_v(s.geom_pos or s.pos)}"/>')
                # the smooth contact law's sphere, its actuators' site (mtg_envs.contact)
                out.append(f'{pad}<site name="{s.name}" type="sphere" size="{s.radius}" '
                           f'pos="{_v(s.pos)}" group="3"/>')
        return out


def contact_custom(contacts, params=None) -> list:
    """``<custom>`` lines declaring the smooth contact: the sphere names and the law's
    parameters (:class:`~mtg_envs.contact.ContactParameters`, default Moco's 2D walking)."""
    from ..contact import PARAM_PREFIX, SPHERES_TEXT, ContactParameters

    if not contacts:
        return []
    params = params or ContactParameters()
    return ([f'<text name="{SPHERES_TEXT}" data="{" ".join(c.name for c in contacts)}"/>']
            + [f'<numeric name="{PARAM_PREFIX}{k}" data="{v:.12g}"/>'
               for k, v in params.as_dict().items()])


def osim_to_mjcf(osim_path, name="hat2d", knee_fit_range=KNEE_FIT_RANGE, contacts=None,
                 planar=True):
    """Return the MJCF text of the model's bodies and joints (no actuators).

    Args:
        osim_path: the ``.osim`` file (OpenSim 4 format).
        name: model name.
        knee_fit_range: coordinate range (rad) over which coupled joints are fitted.
        contacts: contact spheres; default :func:`default_contacts` for both feet.
        planar: reduce to the planar HAT (:mod:`mtg_envs.models.planar`: the sagittal
            coordinates named and signed as the HAT's, the others locked); ``False``
            keeps every coordinate (a 3D model stays 3D).
    Returns:
        ``(mjcf_text, coordinate_names)``; with ``planar``, the text's header comment
        says what was renamed and locked.
    """
    from .planar import MAP_TEXT, plan_planar

    model = read_osim(osim_path)
    if contacts is None:
        contacts = default_contacts("r") + default_contacts("l")
    plan = None
    if planar:
        full, _ = osim_to_mjcf(osim_path, name, knee_fit_range, contacts, planar=False)
        plan = plan_planar(full, os.fspath(osim_path))
    w = _Writer(model, knee_fit_range, contacts, plan)
    roots = w.children.get("ground", [])
    if len(roots) != 1:
        raise OsimFormatError(f"{osim_path}: expected one joint to ground, found {len(roots)}")
    tree = w.body_xml(roots[0], 4, root=True)
    g = R_WORLD @ model.gravity
    src = os.path.basename(osim_path)
    custom = []
    if plan is not None:
        w.notes += [f"planar HAT: {line}" for line in plan.describe()]
        # how a trial's coordinates map onto this model's (mtg_envs.models.planar)
        entries = " ".join(f"{out}={source}:{sign:+d}"
                           for source, (out, sign) in plan.rename.items())
        custom.append(f'<text name="{MAP_TEXT}" data="{entries}"/>')
    custom += contact_custom(contacts)
    custom = ("\n  <custom>" + "".join(f"\n    {c}" for c in custom) + "\n  </custom>"
              if custom else "")
    notes = "\n".join(f"     {n}" for n in w.notes)
    text = f"""<!-- {name}: generated by mtg_envs.models.osim_to_mjcf from {src}
     (model {model.name!r}; the source model's licence and credits apply, e.g. for
     OpenSim's gait10dof18musc: CC BY 3.0, Ajay Seth, Delp et al. 1990, Anderson & Pandy
     1999/2001, Yamaguchi & Zajac 1989, the OpenSim project). Do not edit by hand: regenerate with
     `mtg-envs convert-osim`. Coordinates, signs and body frames are OpenSim's; the root is
     rotated so that MuJoCo's z is up (OpenSim y) and joint axes are MuJoCo's -y.
{notes}
-->
<mujoco>
  <compiler angle="radian" autolimits="true"{' balanceinertia="true"' if w.balance_inertia else ''}/>
  <option timestep="0.002" gravity="{_v(g)}" integrator="implicitfast"/>{custom}
  <visual>
    <global offwidth="640" offheight="480"/>
  </visual>
  <default>
    <default class="bone">
      <geom size="0.03" rgba="0.85 0.8 0.72 1" contype="0" conaffinity="0" group="1" mass="0"/>
    </default>
    <default class="contact">
      <geom rgba="0.3 0.5 0.8 0.6" contype="1" conaffinity="0" condim="3" friction="0.9 0.005 0.0001"
            solref="0.01 1" mass="0" group="2"/>
    </default>
  </default>
  <asset>
    <texture name="sky" type="skybox" builtin="gradient" rgb1=".55 .7 .85" rgb2=".95 .97 1" width="256" height="256"/>
    <texture name="grid" type="2d" builtin="checker" rgb1=".82 .85 .88" rgb2=".72 .75 .8" width="300" height="300"/>
    <material name="grid" texture="grid" texrepeat="1 1" texuniform="true"/>
  </asset>
  <worldbody>
    <light pos="0 -3 4" dir="0 0.6 -0.8" directional="true"/>
    <geom name="floor" type="plane" size="0 0 0.05" material="grid" contype="0" conaffinity="1" condim="3" friction="0.9 0.005 0.0001"/>
    <site name="{FRAME_SITE}" pos="0 0 0" size="0.01" group="3"/>
{chr(10).join(tree)}
  </worldbody>
</mujoco>
"""
    return text, tuple(w.coordinates)


def actuated_mjcf(body_file, name, joints, kind, peak_torque=250.0, residuals=None,
                  contacts=()):
    """MJCF that includes ``body_file`` and adds actuators.

    ``kind="torque"``: one motor ``<joint>_motor`` per joint, ctrlrange +-peak_torque N m.
    ``kind="mtg"``: motors ``<joint>_flexor`` and ``<joint>_extensor`` (unlimited), then a
    velocity damper ``<joint>_mtg_damper`` per joint, for the implicit integration of the
    MTGs' velocity dependence (see mtg_envs.actuation). ``residuals``: pelvis residual actuators
    ``<coordinate>_residual`` with ``{coordinate: peak}``. ``contacts``: the body's contact
    spheres, whose four actuators each (:func:`mtg_envs.contact.contact_actuators_mjcf`)
    come last.
    """
    from ..actuation import damper_mjcf
    from ..contact import contact_actuators_mjcf

    lines = []
    for j in joints:
        if kind == "torque":
            lines.append(f'    <motor name="{j}_motor" joint="{j}" gear="1" '
                         f'ctrlrange="{-peak_torque:g} {peak_torque:g}"/>')
        elif kind == "mtg":
            lines.append(f'    <motor name="{j}_flexor" joint="{j}" gear="1" ctrllimited="false"/>')
            lines.append(f'    <motor name="{j}_extensor" joint="{j}" gear="1" ctrllimited="false"/>')
        else:
            raise ValueError(f"kind must be 'torque' or 'mtg', got {kind!r}")
    if kind == "mtg":
        lines += [f"    {damper_mjcf(j)}" for j in joints]
    for coord, peak in (residuals or {}).items():
        lines.append(f'    <motor name="{coord}_residual" joint="{coord}" gear="1" '
                     f'ctrlrange="{-peak:g} {peak:g}"/>')
    for c in contacts:
        lines += [f"    {a}" for a in contact_actuators_mjcf(c.name, c.radius)]
    what = ("torque-driven: one motor per joint" if kind == "torque" else
            "MTG-driven: a flexor and an extensor motor and a velocity damper per joint, driven "
            "by mtg_envs.actuation")
    body = "\n".join(lines)
    if contacts:
        what += (", plus pelvis residual actuators and the smooth contact's actuators "
                 "(driven by mtg_envs.contact)")
    else:
        what += ", plus pelvis residual actuators"
    return f"""<!-- {name}: {what}. Generated by
     mtg_envs.models.osim_to_mjcf (`mtg-envs convert-osim`). -->
<mujoco model="{name}">
  <include file="{body_file}"/>
  <actuator>
{body}
  </actuator>
</mujoco>
"""


#: Pelvis residual actuators: peak force (N) / moment (N m).
RESIDUALS = {"pelvis_tx": 1000.0, "pelvis_ty": 2000.0, "pelvis_tilt": 500.0}


def convert(osim_path, out_dir, name="hat2d", actuated_joints=None, **kwargs):
    """Write ``<name>_body.xml``, ``<name>.xml`` (torque) and ``<name>_mtg.xml`` to out_dir.

    Returns the list of written paths.
    """
    from ..mtg import HAT2D

    contacts = kwargs.pop("contacts", None)
    if contacts is None:
        contacts = default_contacts("r") + default_contacts("l")
    text, coords = osim_to_mjcf(osim_path, name=name, contacts=contacts, **kwargs)
    if actuated_joints is None:
        actuated_joints = [j for j in HAT2D.joint_names if j in coords]
        missing = [j for j in HAT2D.joint_names if j not in coords]
        if missing:
            import warnings

            warnings.warn(f"{osim_path}: no coordinate for {missing}: those joints get no "
                          "motors or MTGs", UserWarning, stacklevel=2)
    os.makedirs(out_dir, exist_ok=True)
    body_file = f"{name}_body.xml"
    files = {body_file: text,
             f"{name}.xml": actuated_mjcf(body_file, name, actuated_joints, "torque",
                                          residuals=RESIDUALS, contacts=contacts),
             f"{name}_mtg.xml": actuated_mjcf(body_file, f"{name}_mtg", actuated_joints, "mtg",
                                              residuals=RESIDUALS, contacts=contacts)}
    paths = []
    for fname, content in files.items():
        path = os.path.join(out_dir, fname)
        with open(path, "w") as f:
            f.write(content)
        paths.append(path)
    return paths
