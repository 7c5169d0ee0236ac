"""Marker trajectory files (``.trc``): named 3D trajectories in metres."""

from __future__ import annotations

import os
from dataclasses import dataclass

import numpy as np

_UNITS = {"mm": 1e-3, "cm": 1e-2, "m": 1.0}


class TRCFormatError(ValueError):
    """A .trc file is malformed (file, line and reason given)."""


@dataclass
class MarkerTrajectories:
    """Markers of a .trc file: ``positions[name]`` is ``(n_frames, 3)`` in metres.

    Missing samples (empty cells, as gaps are written) are NaN.
    """

    path: str
    time: np.ndarray
    rate: float
    positions: dict


def read_trc(path) -> MarkerTrajectories:
    """Read a .trc file (PathFileType 4), converting its units to metres."""
    path = os.fspath(path)
    with open(path, encoding="utf-8-sig") as f:
        lines = [line.rstrip("\r\n") for line in f]

    def fail(lineno, message):
        raise TRCFormatError(f"{path}, line {lineno}: {message}")

    if len(lines) < 5 or not lines[0].startswith("PathFileType"):
        fail(1, "expected a 'PathFileType' line: not a .trc file")
    keys, vals = lines[1].split("\t"), lines[2].split("\t")
    meta = {k.strip(): v.strip() for k, v in zip(keys, vals)}
    for key in ("DataRate", "NumFrames", "NumMarkers", "Units"):
        if key not in meta:
            fail(2, f"header has no {key}")
    units = meta["Units"]
    if units not in _UNITS:
        fail(3, f"unknown Units {units!r}; expected one of {sorted(_UNITS)}")
    names = [n.strip() for n in lines[3].split("\t")[2:] if n.strip()]
    if len(names) != int(meta["NumMarkers"]):
        fail(4, f"{len(names)} marker names but NumMarkers={meta['NumMarkers']}")
    if len(set(names)) != len(names):
        fail(4, "duplicate marker names")
    rows = []
    for k in range(5, len(lines)):
        if not lines[k].strip():
            continue
        cells = lines[k].split("\t")
        if len(cells) < 2 + 3 * len(names):
            cells += [""] * (2 + 3 * len(names) - len(cells))
        if len(cells) > 2 + 3 * len(names) and any(c.strip() for c in cells[2 + 3 * len(names):]):
            fail(k + 1, f"row has {len(cells)} cells, expected {2 + 3 * len(names)}")
        try:
            rows.append([float(c) if c.strip() else np.nan for c in cells[:2 + 3 * len(names)]])
        except ValueError:
            fail(k + 1, "non-numeric value")
    data = np.array(rows)
    if len(rows) != int(meta["NumFrames"]):
        fail(3, f"NumFrames={meta['NumFrames']} but the file has {len(rows)} frames")
    scale = _UNITS[units]
    positions = {n: data[:, 2 + 3 * i:5 + 3 * i] * scale for i, n in enumerate(names)}
    return MarkerTrajectories(path=path, time=data[:, 1], rate=float(meta["DataRate"]),
                              positions=positions)
