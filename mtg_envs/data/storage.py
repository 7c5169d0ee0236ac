"""OpenSim Storage / motion files (``.sto``, ``.mot``): read and write.

Both header versions are read:

* version 1: a title line, then ``version=1``, ``nRows=``, ``nColumns=``, ``inDegrees=``
  and free text, up to ``endheader``;
* version 3 (OpenSim 4 ``TimeSeriesTable``): ``version=3``, ``OpenSimVersion=``,
  ``DataType=double``, ``inDegrees=``, ... up to ``endheader``, with column labels that
  may be absolute component paths such as ``/jointset/hip_r/hip_flexion_r/value``.

The column row and data rows may be tab- or space-separated, independently (labels
separated by tabs over rows separated by spaces are read, as OpenSim reads them).
``nRows`` and ``nColumns`` (or the older ``datarows N`` / ``datacolumns N`` lines) are
advisory, as in OpenSim: a mismatch is a
:class:`StorageWarning`, not an error. Every value must be a finite number (a NaN or an
infinity, ``1_000`` or any other text is an error naming file, line and column).
Values are returned
exactly as stored: ``inDegrees`` is reported, never applied, because only the caller
knows which columns are angles (a GRF ``.mot`` says ``inDegrees=yes`` but holds forces;
a coordinates file holds translations in metres). :func:`coordinates_in_radians` does
the conversion for coordinate files.

Malformed files raise :class:`StorageFormatError` naming the file, the line and what
was expected. Nothing is dropped silently.
"""

from __future__ import annotations

import os
import warnings
from dataclasses import dataclass, field

import numpy as np

from .text_files import describe_bad_number, parse_number, read_lines


class StorageWarning(UserWarning):
    """A Storage file departs from the format where OpenSim tolerates it."""


class StorageFormatError(ValueError):
    """A Storage / motion file does not follow the format (file, line and reason given)."""

    def __init__(self, path, line, message):
        self.path, self.line = str(path), line
        where = f"{path}, line {line}" if line is not None else str(path)
        super().__init__(f"{where}: {message}")


@dataclass
class Storage:
    """A table of a Storage file.

    Attributes:
        path: the file read.
        title: the first header line of a version-1 file ('' if none).
        header: ``key=value`` header entries (keys as written).
        labels: column labels as written, without the time column.
        time: the time column, s, shape ``(n,)``.
        values: the data, shape ``(n, len(labels))``, as stored.
        in_degrees: the file's ``inDegrees`` flag (False if absent).
    """

    path: str
    title: str
    header: dict
    labels: tuple
    time: np.ndarray
    values: np.ndarray
    in_degrees: bool
    _lookup: dict = field(init=False, repr=False)

    def __post_init__(self):
        self._lookup = {}
        for i, label in enumerate(self.labels):
            for key in {label, short_label(label)}:
                if key in self._lookup and self._lookup[key] != i:
                    self._lookup[key] = None  # ambiguous short name
                else:
                    self._lookup[key] = i

    @property
    def names(self) -> tuple:
        """Short column names (``/jointset/hip_r/hip_flexion_r/value`` -> ``hip_flexion_r``)."""
        return tuple(short_label(label) for label in self.labels)

    def __contains__(self, name) -> bool:
        return self._lookup.get(name) is not None

    def column(self, name: str) -> np.ndarray:
        """The column of a label, full or short (see :func:`short_label`)."""
        i = self._lookup.get(name, -1)
        if i is None:
            raise KeyError(f"{self.path}: column name {name!r} is ambiguous; use the full label")
        if i < 0:
            raise KeyError(f"{self.path}: no column {name!r}; columns are {list(self.labels)}")
        return self.values[:, i]


def short_label(label: str) -> str:
    """Short name of an OpenSim 4 absolute label.

    ``/jointset/hip_r/hip_flexion_r/value`` -> ``hip_flexion_r``;
    ``/jointset/hip_r/hip_flexion_r/speed`` -> ``hip_flexion_r_speed``;
    any other label is returned unchanged.
    """
    if not label.startswith("/"):
        return label
    parts = [p for p in label.split("/") if p]
    if len(parts) >= 2 and parts[-1] == "value":
        return parts[-2]
    if len(parts) >= 2:
        return f"{parts[-2]}_{parts[-1]}"
    return parts[-1] if parts else label


def _split(line: str):
    """Cells of a line: split at tabs if it has any (empty cells kept), else at spaces."""
    line = line.rstrip("\r\n")
    if "\t" in line:
        cells = line.split("\t")
        while cells and cells[-1].strip() == "":  # trailing tabs, as some writers leave
            cells.pop()
        return [c.strip() for c in cells]
    return line.split()


def _flag(path, lineno, key, value):
    v = value.strip().lower()
    if v in ("yes", "true", "1"):
        return True
    if v in ("no", "false", "0"):
        return False
    raise StorageFormatError(path, lineno, f"{key} must be yes or no, got {value.strip()!r}")


def read_storage(path) -> Storage:
    """Read a ``.sto`` / ``.mot`` file (header version 1 or 3)."""
    path = os.fspath(path)
    lines = read_lines(path, StorageFormatError)
    header, title, end = {}, "", None
    for i, raw in enumerate(lines):
        text = raw.strip()
        if text.lower() == "endheader":
            end = i
            break
        words = text.split()
        if len(words) == 2 and words[0] in ("datarows", "datacolumns"):  # old "datarows 901"
            header[words[0]] = words[1]
        if "=" in text:
            key, _, value = text.partition("=")
            header[key.strip()] = value.strip()
        elif i == 0 and text:
            title = text
    if end is None:
        raise StorageFormatError(path, None, "no 'endheader' line: not an OpenSim Storage file "
                                 "(the header must end with a line reading endheader)")
    version = header.get("version", "1")
    if version not in ("1", "3"):
        raise StorageFormatError(path, None, f"unsupported header version={version} "
                                 "(versions 1 and 3 are read)")
    if "DataType" in header and header["DataType"] != "double":
        raise StorageFormatError(path, None, f"DataType={header['DataType']} is not supported "
                                 "(only double)")
    in_degrees = _flag(path, None, "inDegrees", header["inDegrees"]) if "inDegrees" in header \
        else False

    # column labels: the first non-empty line after endheader
    j = end + 1
    while j < len(lines) and not lines[j].strip():
        j += 1
    if j >= len(lines):
        raise StorageFormatError(path, end + 2, "expected a line of column labels after endheader")
    labels = _split(lines[j])
    if not labels or labels[0].lower() != "time":
        raise StorageFormatError(path, j + 1, f"the first column must be 'time', got "
                                 f"{labels[0] if labels else 'nothing'!r}")
    seen = set()
    for label in labels:
        if label in seen:
            raise StorageFormatError(path, j + 1, f"duplicate column label {label!r}")
        seen.add(label)

    rows = []
    for k in range(j + 1, len(lines)):
        if not lines[k].strip():
            continue
        cells = _split(lines[k])
        if len(cells) != len(labels):
            raise StorageFormatError(path, k + 1, f"row has {len(cells)} values, expected "
                                     f"{len(labels)} (one per column label)")
        row = [parse_number(c) for c in cells]
        if None in row:
            c = row.index(None)
            raise StorageFormatError(path, k + 1, f"{describe_bad_number(cells[c])} in column "
                                     f"{labels[c]!r}")
        rows.append(row)
    data = np.array(rows, dtype=float).reshape(len(rows), len(labels))

    # nRows / nColumns, or the older datarows / datacolumns (e.g. the Hamner GRF file)
    for keys, actual, what in ((("nRows", "datarows"), len(rows), "data rows"),
                               (("nColumns", "datacolumns"), len(labels), "column labels")):
        key = next((k for k in keys if k in header), None)
        if key is not None and _advisory_int(header[key]) != actual:
            warnings.warn(f"{path}: header says {key}={header[key]} but the file has {actual} "
                          f"{what}; read as the file is (OpenSim treats the counts as "
                          "advisory)", StorageWarning, stacklevel=2)
    if not rows:
        raise StorageFormatError(path, j + 2, "no data rows after the column labels")
    if len(rows) and np.any(np.diff(data[:, 0]) <= 0):
        k = int(np.argmax(np.diff(data[:, 0]) <= 0))
        raise StorageFormatError(path, None, f"time must increase: row {k + 2} has "
                                 f"t={data[k + 1, 0]} after t={data[k, 0]}")
    return Storage(path=path, title=title, header=header, labels=tuple(labels[1:]),
                   time=data[:, 0].copy(), values=data[:, 1:].copy(), in_degrees=in_degrees)


def _advisory_int(value):
    try:
        return int(value)
    except ValueError:
        return None


def write_storage(path, time, values, labels, *, title="mtg_envs", in_degrees=False,
                  version=1):
    """Write a Storage file (tab-separated) in header version 1 or 3."""
    values = np.asarray(values, dtype=float).reshape(len(time), len(labels))
    lines = []
    if version == 1:
        lines += [title, "version=1", f"nRows={len(time)}", f"nColumns={len(labels) + 1}",
                  f"inDegrees={'yes' if in_degrees else 'no'}"]
    elif version == 3:
        lines += ["DataRate=%g" % (1.0 / np.mean(np.diff(time)) if len(time) > 1 else 0.0),
                  "DataType=double", "version=3", "OpenSimVersion=4.5",
                  f"inDegrees={'yes' if in_degrees else 'no'}"]
    else:
        raise ValueError(f"version must be 1 or 3, got {version}")
    lines += ["endheader", "\t".join(["time", *labels])]
    for t, row in zip(time, values):
        lines.append("\t".join(repr(float(x)) for x in (t, *row)))
    with open(path, "w") as f:
        f.write("\n".join(lines) + "\n")


#: Coordinates whose values are lengths (never converted from degrees).
TRANSLATION_SUFFIXES = ("_tx", "_ty", "_tz")


def coordinates_in_radians(table: Storage, translations=None) -> dict:
    """Coordinates by short name in SI units: angles in rad, translations in m.

    A column is treated as a translation if its short name is in ``translations`` or,
    when that is None, ends in ``_tx``, ``_ty`` or ``_tz`` (OpenSim's naming of the
    gait models' pelvis translations). Angles are converted only if the file says
    ``inDegrees=yes``.
    """
    out = {}
    for label, name in zip(table.labels, table.names):
        is_translation = (name in translations) if translations is not None else \
            name.endswith(TRANSLATION_SUFFIXES)
        col = table.column(label)
        out[name] = np.radians(col) if (table.in_degrees and not is_translation) else col.copy()
    return out


__all__ = ["Storage", "StorageFormatError", "StorageWarning", "read_storage", "write_storage",
           "coordinates_in_radians", "short_label"]
