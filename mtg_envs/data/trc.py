"""Marker trajectory files (``.trc``): named 3D trajectories in metres.

Lenient where OpenSim is: metadata cells are matched to their keys by position, empty
cells included (and, if the two lines differ in length, after dropping the empty ones);
a gap in a trajectory is an empty cell or ``NaN``. Strict where values are bad: a row
cut short, a non-numeric or infinite value, a non-numeric ``NumFrames`` or
``NumMarkers`` are errors naming the file and the line.
"""

from __future__ import annotations

import os
from dataclasses import dataclass

import numpy as np

from .text_files import describe_bad_number, parse_number, read_lines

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


#: Marker positions beyond this distance (m) are taken for a unit or file error.
MAX_POSITION_M = 1e3


def read_trc(path) -> MarkerTrajectories:
    """Read a .trc file (PathFileType 4), converting its units to metres."""
    path = os.fspath(path)

    def error(p, lineno, message):
        return TRCFormatError(f"{p}, line {lineno}: {message}")

    def fail(lineno, message):
        raise error(path, lineno, message)

    lines = read_lines(path, error)
    if len(lines) < 5 or not lines[0].startswith("PathFileType"):
        fail(1, "expected a 'PathFileType' line: not a .trc file")
    keys, vals = lines[1].split("\t"), lines[2].split("\t")
    if len(keys) != len(vals):  # padding differs: match the non-empty cells
        keys = [k for k in keys if k.strip()]
        vals = [v for v in vals if v.strip()]
    meta = {k.strip(): v.strip() for k, v in zip(keys, vals) if k.strip()}
    for key in ("DataRate", "NumFrames", "NumMarkers", "Units"):
        if key not in meta:
            fail(2, f"header has no {key}")
    counts = {}
    for key in ("NumFrames", "NumMarkers"):
        try:
            counts[key] = int(meta[key])
        except ValueError:
            fail(3, f"{key} must be an integer, got {meta[key]!r}")
    rate = parse_number(meta["DataRate"])
    if rate is None or rate <= 0:
        fail(3, f"DataRate must be a positive number, got {meta['DataRate']!r}")
    units = meta["Units"]
    if units not in _UNITS:
        fail(3, f"unknown Units {units!r}; expected one of {sorted(_UNITS)}")
    names = [n.strip() for n in lines[3].split("\t")[2:] if n.strip()]
    if len(names) != counts["NumMarkers"]:
        fail(4, f"{len(names)} marker names but NumMarkers={meta['NumMarkers']}")
    if len(set(names)) != len(names):
        fail(4, "duplicate marker names")
    width = 2 + 3 * len(names)
    rows, row_lines = [], []
    for k in range(5, len(lines)):
        if not lines[k].strip():
            continue
        cells = lines[k].split("\t")
        while len(cells) > width and not cells[-1].strip():
            cells.pop()  # trailing tabs
        if len(cells) != width:
            fail(k + 1, f"row has {len(cells)} cells, expected {width} (frame, time and x, y, "
                        f"z of {len(names)} markers; a row cut short?)")
        row = []
        for c, cell in enumerate(cells):
            value = parse_number(cell)
            if value is None:
                if c >= 2 and cell.strip().lower() in ("", "nan"):
                    value = np.nan  # a gap in the trajectory
                else:
                    what = "frame" if c == 0 else "time" if c == 1 else \
                        f"marker {names[(c - 2) // 3]!r} {'xyz'[(c - 2) % 3]}"
                    fail(k + 1, f"{describe_bad_number(cell)} ({what})")
            row.append(value)
        rows.append(row)
        row_lines.append(k + 1)
    data = np.array(rows).reshape(len(rows), width)
    if len(rows) != counts["NumFrames"]:
        fail(3, f"NumFrames={meta['NumFrames']} but the file has {len(rows)} frames")
    if len(rows) > 1 and np.any(np.diff(data[:, 1]) <= 0):
        fail(6, "time must increase from frame to frame")
    scale = _UNITS[units]
    positions = {n: data[:, 2 + 3 * i:5 + 3 * i] * scale for i, n in enumerate(names)}
    for n, xyz in positions.items():  # 1 km from the lab's origin: a unit or file error
        bad = np.argwhere(np.abs(xyz) > MAX_POSITION_M)
        if len(bad):
            i, c = (int(v) for v in bad[0])
            fail(row_lines[i], f"marker {n!r} {'xyz'[c]} = {data[i, 2 + 3 * names.index(n) + c]:g} "
                        f"{units} is not a plausible position (beyond {MAX_POSITION_M:g} m); "
                        "check the file's Units and contents")
    return MarkerTrajectories(path=path, time=data[:, 1], rate=rate, positions=positions)
