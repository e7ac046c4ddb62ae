"""Export the co-simulation system as an SSP 1.0 file (``SystemStructure.ssd`` plus the FMUs).

The file loads in FMPy's ``fmpy.ssp`` (which simulates it with a fixed-step
Jacobi scheme, connectors starting at 0) and in other SSP 1.0 tools.
"""
from __future__ import annotations

import zipfile
import xml.etree.ElementTree as ET
from pathlib import Path

from fmpy import read_model_description

from .coupling import CONNECTIONS, ORDER

SSD = "http://ssp-standard.org/SSP1/SystemStructureDescription"
SSC = "http://ssp-standard.org/SSP1/SystemStructureCommon"
KINDS = {"input": "input", "output": "output"}
TYPES = {"Real": "Real", "Integer": "Integer", "Boolean": "Boolean"}


def export_ssp(fmus: dict[str, Path], path: Path, name: str = "gnt_cosim") -> Path:
    """Write ``path`` (an .ssp zip) with the FMUs under resources/ and their connections."""
    ET.register_namespace("ssd", SSD)
    ET.register_namespace("ssc", SSC)
    root = ET.Element(f"{{{SSD}}}SystemStructureDescription", version="1.0", name=name)
    system = ET.SubElement(root, f"{{{SSD}}}System", name="system")
    elements = ET.SubElement(system, f"{{{SSD}}}Elements")
    for component in ORDER:
        fmu = Path(fmus[component])
        md = read_model_description(str(fmu))
        element = ET.SubElement(elements, f"{{{SSD}}}Component", name=component,
                                source=f"resources/{component}.fmu", type="application/x-fmu-sharedlibrary")
        connectors = ET.SubElement(element, f"{{{SSD}}}Connectors")
        for v in md.modelVariables:
            if v.causality in KINDS and v.type in TYPES:
                connector = ET.SubElement(connectors, f"{{{SSD}}}Connector", name=v.name, kind=KINDS[v.causality])
                ET.SubElement(connector, f"{{{SSC}}}{TYPES[v.type]}")
    connections = ET.SubElement(system, f"{{{SSD}}}Connections")
    for src, out, dst, inp in CONNECTIONS:
        ET.SubElement(connections, f"{{{SSD}}}Connection", startElement=src, startConnector=out, endElement=dst,
                      endConnector=inp)
    ET.indent(root)
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    with zipfile.ZipFile(path, "w", zipfile.ZIP_DEFLATED) as z:
        z.writestr("SystemStructure.ssd", ET.tostring(root, encoding="UTF-8", xml_declaration=True))
        for component in ORDER:
            z.write(fmus[component], f"resources/{component}.fmu")
    return path
