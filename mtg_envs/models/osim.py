"""Read the parts of an OpenSim 4 ``.osim`` model that a multibody converter needs.

Bodies (mass, centre of mass, inertia), joints (type, parent and child offset frames,
coordinates with ranges) and, for ``CustomJoint``, the spatial transform's six axes
with their functions (``LinearFunction``, ``Constant``, ``MultiplierFunction``,
``SimmSpline``, ``NaturalCubicSpline``, ``PolynomialFunction``). Muscles, markers and geometry are ignored. Units are OpenSim's (m, kg,
rad); frames are OpenSim's (ground y up).
"""

from __future__ import annotations

import os
from dataclasses import dataclass, field

import numpy as np

from ..xml_files import parse_xml


class OsimFormatError(ValueError):
    """The .osim file lacks something the converter needs (file and element given)."""


def _floats(text, n=None, where=""):
    """The finite numbers written in ``text`` (``n`` of them if given)."""
    try:
        vals = [float(x) for x in (text or "").split()]
    except ValueError:
        raise OsimFormatError(f"{where}: expected numbers, got {text!r}") from None
    if n is not None and len(vals) != n:
        raise OsimFormatError(f"{where}: expected {n} numbers, got {text!r}")
    if not all(np.isfinite(vals)):
        raise OsimFormatError(f"{where}: expected finite numbers, got {text!r}")
    return np.array(vals)


#: A body heavier than this (kg) is taken for a unit or file error (a whole human is 40-150).
MAX_BODY_MASS = 1e3


def _mass(body_el, where):
    """A body's mass: present, a finite number, > 0 and plausible (MuJoCo needs a moving
    body's mass positive; OpenSim's example models have none lighter than 0.01 kg)."""
    text = body_el.findtext("mass")
    if text is None:
        raise OsimFormatError(f"{where}: no <mass>")
    (mass,) = _floats(text, 1, f"{where} <mass>")
    if not 0 < mass <= MAX_BODY_MASS:
        raise OsimFormatError(f"{where} <mass>: {mass:g} kg is not a body's mass (must be > 0 "
                              f"and at most {MAX_BODY_MASS:g} kg; check the units)")
    return float(mass)


def rotation_xyz(angles) -> np.ndarray:
    """Rotation matrix of OpenSim's body-fixed X-Y-Z Euler angles (rad)."""
    a, b, c = angles
    rx = np.array([[1, 0, 0], [0, np.cos(a), -np.sin(a)], [0, np.sin(a), np.cos(a)]])
    ry = np.array([[np.cos(b), 0, np.sin(b)], [0, 1, 0], [-np.sin(b), 0, np.cos(b)]])
    rz = np.array([[np.cos(c), -np.sin(c), 0], [np.sin(c), np.cos(c), 0], [0, 0, 1]])
    return rx @ ry @ rz


@dataclass(frozen=True)
class Body:
    name: str
    mass: float
    com: np.ndarray      # m, in the body frame
    inertia: np.ndarray  # kg m^2 about the COM: Ixx Iyy Izz Ixy Ixz Iyz


@dataclass(frozen=True)
class Frame:
    """An offset frame: ``body`` (or ``ground``) with translation (m) and rotation."""

    body: str
    translation: np.ndarray
    rotation: np.ndarray


@dataclass(frozen=True)
class Coordinate:
    name: str
    range: tuple
    locked: bool = False


class Function:
    """A transform-axis function of one coordinate: ``value(q)`` (vectorised)."""

    def __init__(self, kind, evaluate, constant=None):
        self.kind = kind
        self._evaluate = evaluate
        self.constant = constant  # value if the function does not depend on q

    def __call__(self, q):
        return self._evaluate(np.asarray(q, dtype=float))

    @property
    def is_identity(self) -> bool:
        return self.kind == "identity"


@dataclass(frozen=True)
class TransformAxis:
    name: str            # rotation1..3, translation1..3
    coordinate: str | None
    axis: np.ndarray
    function: Function


@dataclass(frozen=True)
class Joint:
    name: str
    kind: str            # PinJoint, WeldJoint, CustomJoint, ...
    parent: Frame
    child: Frame
    coordinates: tuple
    transform: tuple = ()  # CustomJoint's TransformAxis list


@dataclass
class OsimModel:
    path: str
    name: str
    gravity: np.ndarray
    bodies: dict = field(default_factory=dict)
    joints: list = field(default_factory=list)

    def joint_of_child(self, body: str) -> Joint:
        for j in self.joints:
            if j.child.body == body:
                return j
        raise OsimFormatError(f"{self.path}: no joint has body {body!r} as its child")


def _function(elem, where) -> Function:
    """Parse the function element inside a TransformAxis."""
    if elem is None:
        raise OsimFormatError(f"{where}: transform axis without a function")
    tag = elem.tag
    if tag == "LinearFunction":
        a, b = _floats(elem.findtext("coefficients"), 2, where)
        kind = "identity" if (a == 1 and b == 0) else "linear"
        return Function(kind, lambda q: a * q + b, constant=b if a == 0 else None)
    if tag == "Constant":
        v = float(elem.findtext("value"))
        return Function("constant", lambda q: np.full_like(q, v), constant=v)
    if tag == "MultiplierFunction":
        inner = _function(_first_child(elem.find("function"), where), where)
        scale = float(elem.findtext("scale") or 1.0)
        const = None if inner.constant is None else inner.constant * scale
        kind = "constant" if const is not None else ("identity" if inner.is_identity and
                                                     scale == 1 else "nonlinear")
        return Function(kind, lambda q: scale * inner(q), constant=const)
    if tag == "PolynomialFunction":
        # OpenSim's coefficients run from the highest order down (SimTK's Polynomial)
        c = _floats(elem.findtext("coefficients"), where=where)
        if len(c) == 0:
            raise OsimFormatError(f"{where}: PolynomialFunction without coefficients")
        if len(c) <= 2 and (len(c) == 1 or c[0] == 0):
            v = float(c[-1])
            return Function("constant", lambda q: np.full_like(q, v), constant=v)
        kind = "identity" if len(c) == 2 and c[0] == 1 and c[1] == 0 else "nonlinear"
        return Function(kind, lambda q: np.polyval(c, q))
    if tag in ("SimmSpline", "NaturalCubicSpline"):
        x = _floats(elem.findtext("x"), where=where)
        y = _floats(elem.findtext("y"), where=where)
        # SimmSpline's end conditions (Forsythe-Malcolm-Moler) are close to not-a-knot;
        # the difference matters only near the end knots, outside walking's knee range.
        from scipy.interpolate import CubicSpline

        spline = CubicSpline(x, y, bc_type="not-a-knot" if tag == "SimmSpline" else "natural")
        return Function("nonlinear", spline)
    raise OsimFormatError(f"{where}: unsupported function <{tag}>")


def _first_child(elem, where):
    if elem is None or len(elem) == 0:
        raise OsimFormatError(f"{where}: empty <function>")
    return elem[0]


def read_osim(path) -> OsimModel:
    """Parse bodies and joints of an OpenSim 4 model file."""
    path = os.fspath(path)
    root = parse_xml(path, OsimFormatError)
    model_el = root.find("Model")
    if model_el is None:
        raise OsimFormatError(f"{path}: no <Model> element")
    gravity = _floats(model_el.findtext("gravity") or "0 -9.80665 0", 3, f"{path} <gravity>")
    if not 1.0 < float(np.linalg.norm(gravity)) < 30.0:
        raise OsimFormatError(f"{path} <gravity>: |g| = {np.linalg.norm(gravity):g} m/s^2 is "
                              "not a planet's gravity (OpenSim's default is 0 -9.80665 0)")
    model = OsimModel(path=path, name=model_el.get("name", ""), gravity=gravity)
    for b in model_el.iter("Body"):
        name = b.get("name")
        where = f"{path}: <Body name={name!r}>"
        model.bodies[name] = Body(
            name=name, mass=_mass(b, where),
            com=_floats(b.findtext("mass_center"), 3, where),
            inertia=_floats(b.findtext("inertia"), 6, where))
    jointset = model_el.find("JointSet")
    if jointset is None:
        raise OsimFormatError(f"{path}: no <JointSet> (OpenSim 4 format expected)")
    for j in jointset.find("objects") if jointset.find("objects") is not None else jointset:
        model.joints.append(_joint(j, path))
    _check_tree(model, path)
    return model


def _check_tree(model: OsimModel, path) -> None:
    """Every body hangs from ground by exactly one chain of joints: one joint per body as
    its child, no loop. (A body outside the tree would be dropped with its mass.)"""
    parent = {}
    for j in model.joints:
        body = j.child.body
        if body in parent:
            raise OsimFormatError(f"{path}: body {body!r} is the child of two joints "
                                  f"({parent[body][1]!r} and {j.name!r}); a tree has one")
        parent[body] = (j.parent.body, j.name)
    for body in model.bodies:
        seen = [body]
        while seen[-1] != "ground":
            if seen[-1] not in parent:
                mass = model.bodies[body].mass
                raise OsimFormatError(f"{path}: body {body!r} ({mass:.3g} kg) is not connected "
                                      f"to ground: no joint has {seen[-1]!r} as its child")
            up, joint = parent[seen[-1]]
            if up in seen:
                raise OsimFormatError(f"{path}: the joints form a loop at body {up!r} "
                                      f"(joint {joint!r}: {' <- '.join(seen + [up])}); the "
                                      "bodies must form a tree from ground")
            seen.append(up)


def _frame_body(socket):
    socket = (socket or "").strip()
    if socket in ("/ground", "ground", "../ground"):
        return "ground"
    return socket.rstrip("/").split("/")[-1]


def _joint(j, path) -> Joint:
    name = j.get("name")
    where = f"{path}: <{j.tag} name={name!r}>"
    frames = {}
    for f in j.iter("PhysicalOffsetFrame"):
        frames[f.get("name")] = Frame(
            body=_frame_body(f.findtext("socket_parent")),
            translation=_floats(f.findtext("translation"), 3, where),
            rotation=rotation_xyz(_floats(f.findtext("orientation"), 3, where)))

    def frame(socket_tag):
        ref = (j.findtext(socket_tag) or "").strip()
        if ref in frames:
            return frames[ref]
        body = _frame_body(ref)  # a socket straight to a body: identity offset
        if not body:
            raise OsimFormatError(f"{where}: no <{socket_tag}>")
        return Frame(body=body, translation=np.zeros(3), rotation=np.eye(3))

    coords = tuple(
        Coordinate(c.get("name"), tuple(_floats(c.findtext("range") or "-3.1416 3.1416", 2, where)),
                   (c.findtext("locked") or "false").strip() == "true")
        for c in j.iter("Coordinate"))
    transform = ()
    st = j.find("SpatialTransform")
    if st is not None:
        axes = []
        for ta in st.findall("TransformAxis"):
            cname = (ta.findtext("coordinates") or "").strip() or None
            fn_el = next((c for c in ta if c.tag not in ("coordinates", "axis")), None)
            axes.append(TransformAxis(ta.get("name"), cname,
                                      _floats(ta.findtext("axis"), 3, where),
                                      _function(fn_el, f"{where} {ta.get('name')}")))
        transform = tuple(axes)
        declared = {c.name for c in coords}
        named = {ta.coordinate for ta in transform if ta.coordinate}
        if named - declared:
            raise OsimFormatError(f"{where}: a TransformAxis names the coordinate(s) "
                                  f"{sorted(named - declared)}, which the joint does not "
                                  f"declare (its coordinates: {sorted(declared)})")
        if declared - named:
            raise OsimFormatError(f"{where}: the coordinate(s) {sorted(declared - named)} "
                                  "drive no TransformAxis of the joint's SpatialTransform")
    return Joint(name=name, kind=j.tag, parent=frame("socket_parent_frame"),
                 child=frame("socket_child_frame"), coordinates=coords, transform=transform)
