"""Reading OpenSim's text formats: lines of a file, strict numbers, their errors.

Shared by the ``.sto``/``.mot`` and ``.trc`` readers:

* :func:`read_lines` decodes UTF-8 (with or without a byte-order mark), and names the
  file and line where it is not text;
* :func:`parse_number` accepts what C's ``strtod`` writes for a finite number
  (``-1.5e-3``, ``2.``, ``.5``) in ASCII digits and nothing else: not ``1_000`` or
  ``١٢`` (Python's ``float`` would take both), not ``nan`` or ``inf`` (not data: a gap or an overflow), not ``0x1p3``.
"""

from __future__ import annotations

import re

# ASCII digits only: Python's \d and float() also take other scripts' digits ("١٢" is 12)
_NUMBER = re.compile(r"[+-]?(?:[0-9]+\.?[0-9]*|\.[0-9]+)(?:[eE][+-]?[0-9]+)?\Z")
_NON_FINITE = re.compile(r"[+-]?(?:nan|inf|infinity)\Z", re.I)


def read_lines(path, error) -> list[str]:
    """The file's lines without line ends; ``error(path, line, message)`` if not UTF-8."""
    with open(path, "rb") as f:
        data = f.read()
    try:
        text = data.decode("utf-8-sig")
    except UnicodeDecodeError as e:
        line = data[:e.start].count(b"\n") + 1
        raise error(path, line, f"not UTF-8 text (byte 0x{data[e.start]:02x} at offset "
                                f"{e.start}); OpenSim's text files are ASCII") from None
    return text.splitlines()


def parse_number(cell: str):
    """The finite float written in ``cell``, or ``None`` if it is not one (see module)."""
    cell = cell.strip()
    if _NUMBER.match(cell):
        value = float(cell)
        if value == value and abs(value) != float("inf"):  # 1e999 overflows to inf
            return value
    return None


def describe_bad_number(cell: str) -> str:
    cell = cell.strip()
    if _NON_FINITE.match(cell):
        return f"non-finite value {cell!r}"
    if _NUMBER.match(cell):
        return f"value {cell!r} overflows a double"
    return f"non-numeric value {cell!r}"
