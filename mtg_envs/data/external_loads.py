"""OpenSim ExternalLoads ``.xml`` files: which GRF columns act on which body.

Each ``<ExternalForce>`` names the body it is applied to, the frames its force and
point are expressed in, and column *prefixes* in the data file: ``force_identifier``
``ground_force_v`` means columns ``ground_force_vx``, ``..._vy``, ``..._vz``.
"""

from __future__ import annotations

import os
from dataclasses import dataclass

from ..xml_files import parse_xml


class ExternalLoadsError(ValueError):
    """An ExternalLoads file is malformed (file and reason given)."""


@dataclass(frozen=True)
class ExternalForceSpec:
    """One external force of an ExternalLoads file.

    Attributes:
        name: the force's name.
        body: body it is applied to (e.g. ``calcn_r``).
        force_columns, point_columns, torque_columns: the x, y, z column names in the
            data file (``torque_columns`` is empty if the force has no torque identifier).
        force_expressed_in, point_expressed_in: frames of the force and the point.
    """

    name: str
    body: str
    force_columns: tuple
    point_columns: tuple
    torque_columns: tuple
    force_expressed_in: str = "ground"
    point_expressed_in: str = "ground"


@dataclass(frozen=True)
class ExternalLoads:
    """The enabled forces of an ExternalLoads file and its data file (absolute path)."""

    path: str
    forces: tuple
    datafile: str | None


def _text(elem, tag, path, required=True, default=None):
    child = elem.find(tag)
    if child is None or child.text is None or not child.text.strip():
        if required:
            raise ExternalLoadsError(f"{path}: <ExternalForce name="
                                     f"{elem.get('name')!r}> has no <{tag}>")
        return default
    return child.text.strip()


def read_external_loads(path) -> ExternalLoads:
    """Parse an ExternalLoads ``.xml``; disabled forces are left out."""
    path = os.fspath(path)
    root = parse_xml(path, ExternalLoadsError)
    loads = root if root.tag == "ExternalLoads" else root.find("ExternalLoads")
    if loads is None:
        raise ExternalLoadsError(f"{path}: no <ExternalLoads> element")
    forces = []
    for elem in loads.iter("ExternalForce"):
        if (_text(elem, "isDisabled", path, required=False, default="false").lower()
                in ("true", "1")):
            continue
        torque = _text(elem, "torque_identifier", path, required=False)
        forces.append(ExternalForceSpec(
            name=elem.get("name", ""),
            body=_text(elem, "applied_to_body", path),
            force_columns=tuple(_text(elem, "force_identifier", path) + c for c in "xyz"),
            point_columns=tuple(_text(elem, "point_identifier", path) + c for c in "xyz"),
            torque_columns=tuple(torque + c for c in "xyz") if torque else (),
            force_expressed_in=_text(elem, "force_expressed_in_body", path, False, "ground"),
            point_expressed_in=_text(elem, "point_expressed_in_body", path, False, "ground"),
        ))
    if not forces:
        raise ExternalLoadsError(f"{path}: no enabled <ExternalForce>")
    datafile = loads.findtext("datafile")
    if datafile and datafile.strip():
        datafile = os.path.join(os.path.dirname(os.path.abspath(path)), datafile.strip())
    else:
        datafile = None
    return ExternalLoads(path=path, forces=tuple(forces), datafile=datafile)
