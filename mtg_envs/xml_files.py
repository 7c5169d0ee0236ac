"""Parsing OpenSim XML files with errors that name the file."""

from __future__ import annotations

import os
import xml.etree.ElementTree as ET


def parse_xml(path, error: type[Exception]) -> ET.Element:
    """Root element of an XML file; ``error`` (with the file named) if it is not XML."""
    path = os.fspath(path)
    try:
        return ET.parse(path).getroot()
    except ET.ParseError as e:
        raise error(f"{path}: not valid XML ({e})") from None
